//! A small walker over `serde_json::Value` that knows where it is, so every error names the
//! file and the field path (`examples[2].transitions[14][3]`).

use super::IoError;
use serde_json::Value;
use std::path::Path;

/// A JSON value and its path inside a file.
pub struct Located<'a> {
    /// The value.
    pub value: &'a Value,
    /// The file it was read from.
    pub file: &'a Path,
    /// Its path inside the file (`examples[2].demos[0]`).
    pub path: String,
}

impl<'a> Located<'a> {
    /// The root of a document.
    pub fn root(value: &'a Value, file: &'a Path) -> Self {
        Located {
            value,
            file,
            path: String::new(),
        }
    }
    /// Field path as written in errors (`(root)` for the document).
    pub fn path(&self) -> &str {
        if self.path.is_empty() {
            "(root)"
        } else {
            &self.path
        }
    }
    /// An error at this node.
    pub fn err(&self, message: impl Into<String>) -> IoError {
        IoError::invalid(self.file, self.path(), message)
    }
    /// A required object field.
    pub fn get(&self, key: &str) -> Result<Located<'a>, IoError> {
        self.opt(key)?
            .ok_or_else(|| self.err(format!("missing field \"{key}\"")))
    }
    /// An optional object field (`null` counts as missing).
    pub fn opt(&self, key: &str) -> Result<Option<Located<'a>>, IoError> {
        let obj = self
            .value
            .as_object()
            .ok_or_else(|| self.err(format!("expected an object, found {}", kind(self.value))))?;
        Ok(obj.get(key).filter(|v| !v.is_null()).map(|v| Located {
            value: v,
            file: self.file,
            path: if self.path.is_empty() {
                key.to_string()
            } else {
                format!("{}.{key}", self.path)
            },
        }))
    }
    /// The elements of an array.
    pub fn items(&self) -> Result<Vec<Located<'a>>, IoError> {
        let arr = self
            .value
            .as_array()
            .ok_or_else(|| self.err(format!("expected an array, found {}", kind(self.value))))?;
        Ok(arr
            .iter()
            .enumerate()
            .map(|(i, v)| Located {
                value: v,
                file: self.file,
                path: format!("{}[{i}]", self.path),
            })
            .collect())
    }
    /// A finite number.
    pub fn f64(&self) -> Result<f64, IoError> {
        match self.value.as_f64() {
            Some(x) if x.is_finite() => Ok(x),
            _ => Err(self.err(format!(
                "expected a finite number, found {}",
                kind(self.value)
            ))),
        }
    }
    /// A non-negative integer.
    pub fn usize(&self) -> Result<usize, IoError> {
        self.value.as_u64().map(|x| x as usize).ok_or_else(|| {
            self.err(format!(
                "expected a non-negative integer, found {}",
                show(self.value)
            ))
        })
    }
    /// A string.
    pub fn str(&self) -> Result<&'a str, IoError> {
        self.value
            .as_str()
            .ok_or_else(|| self.err(format!("expected a string, found {}", kind(self.value))))
    }
    /// An array of finite numbers.
    pub fn f64s(&self) -> Result<Vec<f64>, IoError> {
        self.items()?.iter().map(|n| n.f64()).collect()
    }
    /// An array of non-negative integers.
    pub fn usizes(&self) -> Result<Vec<usize>, IoError> {
        self.items()?.iter().map(|n| n.usize()).collect()
    }
    /// A `[a, b]` pair of non-negative integers.
    pub fn pair(&self, what: &str) -> Result<(usize, usize), IoError> {
        let items = self.items().map_err(|_| {
            self.err(format!(
                "expected a {what} pair, found {}",
                show(self.value)
            ))
        })?;
        if items.len() != 2 {
            return Err(self.err(format!(
                "expected a {what} pair, found {} numbers",
                items.len()
            )));
        }
        Ok((items[0].usize()?, items[1].usize()?))
    }
}

fn kind(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

fn show(v: &Value) -> String {
    let s = v.to_string();
    if s.len() > 40 {
        format!("{}…", &s[..40])
    } else {
        s
    }
}
