//! PNG output (atomic).

use super::{write_atomic, IoError};
use crate::render::Canvas;
use std::path::Path;

/// Encodes `img` as PNG and writes it atomically.
pub fn write_png(path: &Path, img: &Canvas) -> Result<(), IoError> {
    let mut bytes = Vec::new();
    let enc = image::codecs::png::PngEncoder::new(&mut bytes);
    image::ImageEncoder::write_image(
        enc,
        &img.pixels,
        img.width as u32,
        img.height as u32,
        image::ExtendedColorType::Rgb8,
    )
    .map_err(|e| IoError::Write {
        path: path.to_path_buf(),
        cause: std::io::Error::other(e.to_string()),
    })?;
    write_atomic(path, &bytes)
}
