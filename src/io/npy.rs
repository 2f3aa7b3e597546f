//! `.npy` arrays (float32/float64 features, bool masks), read with validation and written
//! atomically.

use super::{read_bytes, write_atomic, IoError};
use std::path::Path;

/// A float array read from `.npy`, converted to `f32` (features) with its shape.
pub struct NpyArray<T> {
    pub shape: Vec<usize>,
    pub data: Vec<T>,
}

fn header(path: &Path, bytes: &[u8]) -> Result<(String, Vec<usize>), IoError> {
    let npy = npyz::NpyFile::new(bytes).map_err(|e| {
        IoError::invalid(path, "(npy header)", format!("not a valid .npy file: {e}"))
    })?;
    if npy.order() != npyz::Order::C {
        return Err(IoError::invalid(
            path,
            "(npy header)",
            "Fortran-ordered arrays are not supported; save with np.ascontiguousarray",
        ));
    }
    let dtype = npy.dtype().descr().trim_matches('\'').to_string();
    let shape = npy.shape().iter().map(|&s| s as usize).collect();
    Ok((dtype, shape))
}

/// Reads a float32 or float64 array as `f32`, with `ndim` dimensions.
pub fn read_f32(path: &Path, ndim: usize) -> Result<NpyArray<f32>, IoError> {
    let bytes = read_bytes(path)?;
    let (dtype, shape) = header(path, &bytes)?;
    if shape.len() != ndim {
        return Err(IoError::invalid(
            path,
            "(npy shape)",
            format!("expected {ndim} dimensions, found shape {shape:?}"),
        ));
    }
    let npy = npyz::NpyFile::new(&bytes[..]).expect("header parsed above");
    let read_err = |e: std::io::Error| {
        IoError::invalid(
            path,
            "(npy data)",
            format!("truncated or unreadable data: {e}"),
        )
    };
    let data: Vec<f32> = match dtype.as_str() {
        "<f4" | ">f4" => npy.into_vec::<f32>().map_err(read_err)?,
        "<f8" | ">f8" => npy
            .into_vec::<f64>()
            .map_err(read_err)?
            .into_iter()
            .map(|x| x as f32)
            .collect(),
        other => {
            return Err(IoError::invalid(
                path,
                "(npy dtype)",
                format!("dtype {other} is not supported: use float32 or float64"),
            ))
        }
    };
    if data.len() != shape.iter().product::<usize>() {
        return Err(IoError::invalid(
            path,
            "(npy data)",
            "data length disagrees with the shape",
        ));
    }
    Ok(NpyArray { shape, data })
}

/// Reads a 2-D float array as `f64` (true costs).
pub fn read_f64_2d(path: &Path) -> Result<NpyArray<f64>, IoError> {
    let a = read_f32(path, 2)?;
    Ok(NpyArray {
        shape: a.shape,
        data: a.data.into_iter().map(|x| x as f64).collect(),
    })
}

/// Reads a 2-D bool mask (dtype `|b1`; uint8 0/1 accepted too).
pub fn read_mask(path: &Path) -> Result<NpyArray<bool>, IoError> {
    let bytes = read_bytes(path)?;
    let (dtype, shape) = header(path, &bytes)?;
    if shape.len() != 2 {
        return Err(IoError::invalid(
            path,
            "(npy shape)",
            format!("expected 2 dimensions, found shape {shape:?}"),
        ));
    }
    let npy = npyz::NpyFile::new(&bytes[..]).expect("header parsed above");
    let read_err = |e: std::io::Error| {
        IoError::invalid(
            path,
            "(npy data)",
            format!("truncated or unreadable data: {e}"),
        )
    };
    let data: Vec<bool> = match dtype.as_str() {
        "|b1" => npy.into_vec::<bool>().map_err(read_err)?,
        "|u1" => npy
            .into_vec::<u8>()
            .map_err(read_err)?
            .into_iter()
            .map(|x| x != 0)
            .collect(),
        other => {
            return Err(IoError::invalid(
                path,
                "(npy dtype)",
                format!("dtype {other} is not supported for a mask: use bool"),
            ))
        }
    };
    Ok(NpyArray { shape, data })
}

fn write<T: npyz::Serialize + npyz::AutoSerialize + Copy>(
    path: &Path,
    shape: &[usize],
    data: &[T],
) -> Result<(), IoError> {
    use npyz::WriterBuilder;
    let mut out = Vec::with_capacity(std::mem::size_of_val(data) + 128);
    let err = |e: std::io::Error| IoError::Write {
        path: path.to_path_buf(),
        source: e,
    };
    let shape: Vec<u64> = shape.iter().map(|&s| s as u64).collect();
    let mut w = npyz::WriteOptions::new()
        .default_dtype()
        .shape(&shape)
        .writer(&mut out)
        .begin_nd()
        .map_err(err)?;
    w.extend(data.iter().copied()).map_err(err)?;
    w.finish().map_err(err)?;
    write_atomic(path, &out)
}

/// Writes a float32 array.
pub fn write_f32(path: &Path, shape: &[usize], data: &[f32]) -> Result<(), IoError> {
    write(path, shape, data)
}
/// Writes a float64 array.
pub fn write_f64(path: &Path, shape: &[usize], data: &[f64]) -> Result<(), IoError> {
    write(path, shape, data)
}
/// Writes a bool mask.
pub fn write_mask(path: &Path, shape: &[usize], data: &[bool]) -> Result<(), IoError> {
    write(path, shape, data)
}
