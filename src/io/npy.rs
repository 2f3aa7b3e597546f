//! `.npy` arrays (float32/float64 features, bool masks), read with validation and written
//! atomically.

use super::{read_bytes, write_atomic, IoError};
use std::path::Path;

/// A float array read from `.npy`, converted to `f32` (features) with its shape.
pub struct NpyArray<T> {
    /// The array's shape (C order).
    pub shape: Vec<usize>,
    /// The values, row-major.
    pub data: Vec<T>,
}

fn header(path: &Path, bytes: &[u8]) -> Result<(String, Vec<usize>), IoError> {
    // Only plain dtypes are supported: reject structured ones (lists in 'descr') before the
    // general header parser sees them (deeply nested lists make it very slow).
    let bad = |m: &str| IoError::invalid(path, "(npy header)", m.to_string());
    if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
        return Err(bad("not a valid .npy file: missing the \\x93NUMPY magic"));
    }
    let (start, len) = match bytes[6] {
        1 => (10usize, u16::from_le_bytes([bytes[8], bytes[9]]) as usize),
        2 | 3 if bytes.len() >= 12 => (
            12,
            u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize,
        ),
        v => {
            return Err(bad(&format!(
                "not a valid .npy file: unknown format version {v}"
            )))
        }
    };
    let text = bytes
        .get(start..start.saturating_add(len))
        .ok_or_else(|| bad("not a valid .npy file: truncated header"))?;
    if text.contains(&b'[') {
        return Err(bad(
            "structured dtypes are not supported: use float32 or float64 (bool for masks)",
        ));
    }
    let count = |c: u8| text.iter().filter(|&&b| b == c).count();
    if count(b'{') != 1 || count(b'}') != 1 || count(b'(') != 1 || count(b')') != 1 {
        return Err(bad(
            "not a valid .npy file: the header is not one dict with one shape tuple",
        ));
    }
    // the shape's element count must fit before the header parser multiplies it out
    let open = text.iter().position(|&b| b == b'(').unwrap_or(0);
    let close = text.iter().position(|&b| b == b')').unwrap_or(0);
    if close > open {
        let dims = String::from_utf8_lossy(&text[open + 1..close]).into_owned();
        let mut total: u64 = 1;
        for d in dims.split(',').map(str::trim).filter(|d| !d.is_empty()) {
            let v: u64 = d
                .parse()
                .map_err(|_| bad(&format!("not a valid .npy file: shape entry {d:?}")))?;
            total = total
                .checked_mul(v)
                .filter(|t| *t <= 1 << 40)
                .ok_or_else(|| bad(&format!("shape ({dims}) is too large")))?;
        }
    }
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
    let shape: Vec<usize> = npy.shape().iter().map(|&s| s as usize).collect();
    // check the data length against the header before anything is allocated from it
    let offset = match bytes.get(6) {
        Some(1) => 10 + u16::from_le_bytes([bytes[8], bytes[9]]) as usize,
        _ => {
            12 + bytes
                .get(8..12)
                .map_or(0, |b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize)
        }
    };
    let item = match dtype.as_str() {
        "<f8" | ">f8" | "<i8" | ">i8" | "<u8" | ">u8" => 8,
        "<f4" | ">f4" | "<i4" | ">i4" | "<u4" | ">u4" => 4,
        "|b1" | "|u1" | "|i1" => 1,
        other => {
            return Err(IoError::invalid(
                path,
                "(npy dtype)",
                format!(
                    "dtype {} ({other}) is not supported: use float32 or float64 (features, costs) or bool (masks)",
                    dtype_name(other)
                ),
            ))
        }
    };
    let expected = shape
        .iter()
        .try_fold(item, |acc: usize, &s| acc.checked_mul(s))
        .ok_or_else(|| {
            IoError::invalid(path, "(npy shape)", format!("shape {shape:?} is too large"))
        })?;
    let available = bytes.len().saturating_sub(offset);
    if expected != available {
        return Err(IoError::invalid(
            path,
            "(npy data)",
            format!("the header's shape {shape:?} needs {expected} bytes of data, the file has {available}: truncated or corrupt"),
        ));
    }
    Ok((dtype, shape))
}

/// NumPy's name for a dtype descriptor (`<f2` → `float16`), for errors.
fn dtype_name(descr: &str) -> String {
    let code = descr.trim_start_matches(['<', '>', '|', '=']);
    let (kind, size) = code.split_at(
        code.find(|c: char| c.is_ascii_digit())
            .unwrap_or(code.len()),
    );
    let bits = size.parse::<usize>().map(|b| b * 8).unwrap_or(0);
    match kind {
        "f" => format!("float{bits}"),
        "i" => format!("int{bits}"),
        "u" => format!("uint{bits}"),
        "c" => format!("complex{bits}"),
        "b" => "bool".into(),
        "O" => "object".into(),
        "U" => "str (unicode)".into(),
        "S" => "bytes".into(),
        "M" => "datetime64".into(),
        "m" => "timedelta64".into(),
        _ => "unknown".into(),
    }
}

/// Parses and checks the header (including the number of dimensions) and opens the data.
/// dtype string, shape and the opened reader.
type Opened<'a> = (String, Vec<usize>, npyz::NpyFile<&'a [u8]>);

fn open<'a>(bytes: &'a [u8], path: &Path, ndim: usize) -> Result<Opened<'a>, IoError> {
    let (dtype, shape) = header(path, bytes)?;
    if shape.len() != ndim {
        return Err(IoError::invalid(
            path,
            "(npy shape)",
            format!("expected {ndim} dimensions, found shape {shape:?}"),
        ));
    }
    let npy = npyz::NpyFile::new(bytes).expect("header parsed above");
    Ok((dtype, shape, npy))
}

fn read_err(path: &Path) -> impl Fn(std::io::Error) -> IoError + '_ {
    move |e| {
        IoError::invalid(
            path,
            "(npy data)",
            format!("truncated or unreadable data: {e}"),
        )
    }
}

/// Reads a float32 or float64 array as `f32`, with `ndim` dimensions. The file is
/// memory-mapped, not read into a buffer first: its data are copied once, into the array.
pub fn read_f32(path: &Path, ndim: usize) -> Result<NpyArray<f32>, IoError> {
    let file = std::fs::File::open(path).map_err(|cause| IoError::Read {
        path: path.to_path_buf(),
        cause,
    })?;
    // SAFETY: the map is read once, here, and dropped before returning; a file truncated
    // meanwhile by another process could fault the read, as with any memory map.
    // (populated: the pages are mapped in one call rather than one fault at a time)
    match unsafe { memmap2::MmapOptions::new().populate().map(&file) } {
        Ok(map) => parse_f32(&map, path, ndim),
        // empty files and special files cannot be mapped: read them
        Err(_) => parse_f32(&read_bytes(path)?, path, ndim),
    }
}

/// [`read_f32`] that keeps a little-endian float32 file mapped and reads its data in place
/// (no copy and no fresh memory for them); other files (float64, big-endian, unaligned
/// data, files that cannot be mapped) are read as by `read_f32`. The same checks and errors.
///
/// The mapping lives as long as the array (and its clones). A file truncated by another
/// process meanwhile makes a later read fault (SIGBUS), as with any memory map: for a
/// short-lived reader of files nobody rewrites meanwhile (`mmp plan`); a long run that
/// reads its data many times should copy them with `read_f32`.
pub fn read_f32_in_place(
    path: &Path,
    ndim: usize,
) -> Result<(Vec<usize>, crate::mem::F32Array), IoError> {
    let file = std::fs::File::open(path).map_err(|cause| IoError::Read {
        path: path.to_path_buf(),
        cause,
    })?;
    // SAFETY: as for `read_f32`, but the map outlives this call (see above): a file truncated
    // while it is mapped faults the reader instead of returning an error.
    let Ok(map) = (unsafe { memmap2::MmapOptions::new().populate().map(&file) }) else {
        let a = parse_f32(&read_bytes(path)?, path, ndim)?;
        return Ok((a.shape, a.data.into()));
    };
    let (dtype, shape, _) = open(&map, path, ndim)?;
    let map = std::sync::Arc::new(map);
    if dtype == "<f4" {
        let n = shape.iter().product();
        if let Some(data) = crate::mem::F32Array::mapped(map.clone(), data_start(&map), n) {
            return Ok((shape, data));
        }
    }
    // another dtype, or data the map cannot hand out in place (`parse_f32` names what is
    // wrong with them, if anything)
    let a = parse_f32(&map, path, ndim)?;
    Ok((a.shape, a.data.into()))
}

/// [`read_f32`] on bytes already in memory (`path` is only named in errors).
pub fn parse_f32(bytes: &[u8], path: &Path, ndim: usize) -> Result<NpyArray<f32>, IoError> {
    parse_floats(bytes, path, ndim)
}

/// A float element type arrays are read as (float32 and float64 files convert into it).
trait Float: npyz::Deserialize + Sized {
    fn of_f32(x: f32) -> Self;
    fn of_f64(x: f64) -> Self;
    /// The element from its little-endian bytes (`size_of::<Self>()` of them).
    fn of_le(b: &[u8]) -> Self;
}

/// Where the data of a well-formed .npy file starts (after the magic, the version, the
/// header length and the header; `header` has checked all four).
fn data_start(bytes: &[u8]) -> usize {
    match bytes[6] {
        1 => 10 + u16::from_le_bytes([bytes[8], bytes[9]]) as usize,
        _ => 12 + u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize,
    }
}

impl Float for f32 {
    fn of_f32(x: f32) -> Self {
        x
    }
    fn of_f64(x: f64) -> Self {
        x as f32
    }
    fn of_le(b: &[u8]) -> Self {
        f32::from_le_bytes(b.try_into().expect("4 bytes"))
    }
}

impl Float for f64 {
    fn of_f32(x: f32) -> Self {
        f64::from(x)
    }
    fn of_f64(x: f64) -> Self {
        x
    }
    fn of_le(b: &[u8]) -> Self {
        f64::from_le_bytes(b.try_into().expect("8 bytes"))
    }
}

/// A float32 or float64 array of `ndim` dimensions as `T`, its length checked.
fn parse_floats<T: Float>(bytes: &[u8], path: &Path, ndim: usize) -> Result<NpyArray<T>, IoError> {
    let (dtype, shape, npy) = open(bytes, path, ndim)?;
    let read_err = read_err(path);
    let width = std::mem::size_of::<T>();
    let n: usize = shape.iter().product();
    let data: Vec<T> = match dtype.as_str() {
        // little-endian in the file's own width: one pass over the bytes (a plain copy
        // once compiled), the length checked first
        "<f4" | "<f8" if width == dtype[2..].parse::<usize>().unwrap_or(0) => {
            let start = data_start(bytes);
            let body = bytes
                .get(start..)
                .and_then(|b| b.get(..n.checked_mul(width)?))
                .ok_or_else(|| {
                    IoError::invalid(path, "(npy data)", "truncated data: shorter than the shape")
                })?;
            let mut data = crate::mem::vec_with_huge_pages(n);
            data.extend(body.chunks_exact(width).map(T::of_le));
            data
        }
        // the file's own width: read in bulk
        "<f4" | ">f4" if width == 4 => npy.into_vec::<T>().map_err(read_err)?,
        "<f8" | ">f8" if width == 8 => npy.into_vec::<T>().map_err(read_err)?,
        // the other width: read in bulk, then converted
        "<f4" | ">f4" => npy
            .into_vec::<f32>()
            .map_err(read_err)?
            .into_iter()
            .map(T::of_f32)
            .collect(),
        "<f8" | ">f8" => npy
            .into_vec::<f64>()
            .map_err(read_err)?
            .into_iter()
            .map(T::of_f64)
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

/// Reads a float32 or float64 array as `f64`, with `ndim` dimensions (edge features,
/// coordinates and true costs of graphs keep their precision).
pub fn read_f64(path: &Path, ndim: usize) -> Result<NpyArray<f64>, IoError> {
    parse_floats(&read_bytes(path)?, path, ndim)
}

/// Reads an integer array (int32, int64, uint32 or uint64) of `ndim` dimensions as
/// indices: a negative entry is an error naming its position.
pub fn read_indices(path: &Path, ndim: usize) -> Result<NpyArray<usize>, IoError> {
    let bytes = read_bytes(path)?;
    let (dtype, shape, npy) = open(&bytes, path, ndim)?;
    let read_err = read_err(path);
    let signed: Vec<i64> = match dtype.as_str() {
        "<i8" | ">i8" => npy.into_vec::<i64>().map_err(read_err)?,
        "<i4" | ">i4" => npy
            .into_vec::<i32>()
            .map_err(read_err)?
            .into_iter()
            .map(i64::from)
            .collect(),
        "<u4" | ">u4" => npy
            .into_vec::<u32>()
            .map_err(read_err)?
            .into_iter()
            .map(i64::from)
            .collect(),
        "<u8" | ">u8" => npy
            .into_vec::<u64>()
            .map_err(read_err)?
            .into_iter()
            .map(|x| i64::try_from(x).unwrap_or(-1))
            .collect(),
        other => {
            return Err(IoError::invalid(
                path,
                "(npy dtype)",
                format!("dtype {other} is not supported: use int32 or int64"),
            ))
        }
    };
    if signed.len() != shape.iter().product::<usize>() {
        return Err(IoError::invalid(
            path,
            "(npy data)",
            "data length disagrees with the shape",
        ));
    }
    let data = signed
        .iter()
        .enumerate()
        .map(|(i, &x)| {
            usize::try_from(x).map_err(|_| {
                IoError::invalid(
                    path,
                    "(npy data)",
                    format!("entry {i} is {x}: indices must be ≥ 0"),
                )
            })
        })
        .collect::<Result<_, _>>()?;
    Ok(NpyArray { shape, data })
}

/// Writes an int64 array of indices.
pub fn write_indices(path: &Path, shape: &[usize], data: &[usize]) -> Result<(), IoError> {
    let data: Vec<i64> = data.iter().map(|&x| x as i64).collect();
    write(path, shape, &data)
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
    parse_mask(&read_bytes(path)?, path)
}

/// [`read_mask`] on bytes already in memory (`path` is only named in errors).
pub fn parse_mask(bytes: &[u8], path: &Path) -> Result<NpyArray<bool>, IoError> {
    let (dtype, shape, npy) = open(bytes, path, 2)?;
    let read_err = read_err(path);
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
        cause: e,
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A version-1 .npy file of `descr` with `shape` and `data` bytes.
    fn npy(descr: &str, shape: &str, data: &[u8]) -> Vec<u8> {
        let mut header =
            format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape}, }}");
        while (10 + header.len() + 1) % 64 != 0 {
            header.push(' ');
        }
        header.push('\n');
        let mut out = b"\x93NUMPY\x01\x00".to_vec();
        out.extend_from_slice(&(header.len() as u16).to_le_bytes());
        out.extend_from_slice(header.as_bytes());
        out.extend_from_slice(data);
        out
    }

    #[test]
    fn little_endian_floats_read_in_bulk_equal_their_values() {
        let xs = [0.0f32, -1.5, 3.25e-7, f32::MAX, 7.0, 1.0];
        let bytes: Vec<u8> = xs.iter().flat_map(|x| x.to_le_bytes()).collect();
        let a = parse_f32(&npy("<f4", "(2, 3)", &bytes), "a.npy".as_ref(), 2).unwrap();
        assert_eq!(a.shape, vec![2, 3]);
        assert_eq!(a.data, xs);
        let ys = [1.0f64 / 3.0, -2.0, 1e300];
        let bytes: Vec<u8> = ys.iter().flat_map(|x| x.to_le_bytes()).collect();
        let b = parse_floats::<f64>(&npy("<f8", "(3,)", &bytes), "b.npy".as_ref(), 1).unwrap();
        assert_eq!(b.data, ys);
        // the other width converts
        let c = parse_f32(&npy("<f8", "(3,)", &bytes), "c.npy".as_ref(), 1).unwrap();
        assert_eq!(c.data, ys.map(|y| y as f32));
    }

    #[test]
    fn truncated_data_is_an_error_naming_the_file() {
        let bytes: Vec<u8> = [1.0f32; 5].iter().flat_map(|x| x.to_le_bytes()).collect();
        let Err(err) = parse_f32(&npy("<f4", "(2, 3)", &bytes), "short.npy".as_ref(), 2) else {
            panic!("five floats read as six");
        };
        let text = err.to_string();
        assert!(
            text.contains("short.npy") && text.contains("truncated"),
            "{text}"
        );
    }
}
