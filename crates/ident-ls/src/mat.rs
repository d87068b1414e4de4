//! MATLAB Level 5 MAT-files (`save -v6`, and `-v7` with zlib-compressed elements) as flight
//! records, read by a small pure-Rust reader.
//!
//! What is read: real numeric arrays of every class (`double`, `single`, the integer
//! classes and `logical`, whatever smaller type MATLAB stored them in), two-dimensional, and
//! structs holding them (a field is named `s.field`, nested structs `s.a.b`; struct arrays
//! of more than one element are skipped). Character arrays, cells, sparse matrices and
//! objects are skipped too: naming one as a column is an error that says what it is.
//! MATLAB v7.3 files are HDF5 files and are refused with a message that says so.
//!
//! A record takes its columns from the variables ([`read_mat`]): a vector variable (`N x 1`
//! or `1 x N`) is a column by its name; a column of a matrix variable (`N x k`, one row per
//! sample, as SIDPAC and FVSysID store their data) is addressed by the variable name and a
//! 1-based column index ([`ColumnSpec::index`]), as MATLAB's `data(:, 3)`.
//!
//! Limits: the file is read with the cap of a CSV record ([`MAX_CSV_BYTES`]), and the
//! decompressed elements of a v7 file together may not exceed [`MAX_MAT_INFLATED_BYTES`].

use crate::data::{assemble, check_columns, check_value, ColumnSpec, MAX_CSV_BYTES};
use crate::error::IdentError;
use std::path::Path;

/// The largest total size of the decompressed elements of one v7 file (1 GiB): a file that
/// inflates beyond it (a "zip bomb") is refused.
pub const MAX_MAT_INFLATED_BYTES: usize = 1 << 30;

/// One numeric variable of a MAT-file: a real two-dimensional array, column-major.
#[derive(Debug, Clone, PartialEq)]
pub struct MatArray {
    /// The variable's name (`s.field` for a struct's field).
    pub name: String,
    /// Rows.
    pub rows: usize,
    /// Columns.
    pub cols: usize,
    /// `rows * cols` values, column-major (MATLAB's order), converted to `f64`.
    pub data: Vec<f64>,
}

impl MatArray {
    /// True for an `N x 1` or `1 x N` array (and `1 x 1`).
    pub fn is_vector(&self) -> bool {
        self.rows == 1 || self.cols == 1
    }

    /// Column `j` (0-based) of the array.
    pub fn column(&self, j: usize) -> &[f64] {
        &self.data[j * self.rows..(j + 1) * self.rows]
    }
}

/// The variables of a MAT-file that are not numeric arrays: what they are, for messages.
#[derive(Debug, Clone, PartialEq)]
pub struct MatContents {
    /// The numeric arrays, in file order.
    pub arrays: Vec<MatArray>,
    /// Variables that were skipped, with what they are (`char array`, `cell array`,
    /// `complex double`, `3-D array`, ...).
    pub skipped: Vec<(String, String)>,
}

impl MatContents {
    /// The array named `name`.
    pub fn get(&self, name: &str) -> Option<&MatArray> {
        self.arrays.iter().find(|a| a.name == name)
    }

    fn names(&self) -> String {
        let names: Vec<&str> = self.arrays.iter().map(|a| a.name.as_str()).collect();
        if names.is_empty() {
            "none".into()
        } else {
            names.join(", ")
        }
    }
}

/// True when `bytes` begin like a MAT-file (the text header `MATLAB `).
pub fn looks_like_mat(bytes: &[u8]) -> bool {
    bytes.starts_with(b"MATLAB ")
}

/// Reads the numeric variables of a Level 5 MAT-file held in `bytes`; `source` names the
/// file in errors. Errors: not a MAT-file, a v7.3 (HDF5) file, a truncated or malformed
/// element, a compressed element that does not inflate, more than
/// [`MAX_MAT_INFLATED_BYTES`] inflated.
pub fn read_mat_contents(source: &str, bytes: &[u8]) -> Result<MatContents, IdentError> {
    let err = |m: String| IdentError::data(source, None, None, None, m);
    if bytes.starts_with(b"MATLAB 7.3")
        || bytes.len() >= 8 && bytes[..8] == *b"\x89HDF\r\n\x1a\n"
        || bytes.len() >= 520 && bytes[512..520] == *b"\x89HDF\r\n\x1a\n"
    {
        return Err(err(V73.into()));
    }
    if bytes.len() < 128 || !looks_like_mat(bytes) {
        return Err(err(
            "not a MATLAB MAT-file (no `MATLAB 5.0 MAT-file` header)".into(),
        ));
    }
    let big = match &bytes[126..128] {
        b"IM" => false,
        b"MI" => true,
        _ => {
            return Err(err(
                "not a MATLAB Level 5 MAT-file (no endian indicator)".into()
            ))
        }
    };
    let version = if big {
        u16::from_be_bytes([bytes[124], bytes[125]])
    } else {
        u16::from_le_bytes([bytes[124], bytes[125]])
    };
    if version == 0x0200 {
        return Err(err(V73.into()));
    }
    let mut reader = Reader {
        source,
        big,
        inflated: 0,
        out: MatContents {
            arrays: Vec::new(),
            skipped: Vec::new(),
        },
    };
    reader.top_level(&bytes[128..])?;
    Ok(reader.out)
}

const V73: &str = "MATLAB v7.3 (HDF5) files are not supported; save with -v7";

const MI_INT8: u32 = 1;
const MI_UINT8: u32 = 2;
const MI_INT16: u32 = 3;
const MI_UINT16: u32 = 4;
const MI_INT32: u32 = 5;
const MI_UINT32: u32 = 6;
const MI_SINGLE: u32 = 7;
const MI_DOUBLE: u32 = 9;
const MI_INT64: u32 = 12;
const MI_UINT64: u32 = 13;
const MI_MATRIX: u32 = 14;
const MI_COMPRESSED: u32 = 15;

struct Reader<'s> {
    source: &'s str,
    big: bool,
    inflated: usize,
    out: MatContents,
}

/// A data element: its type and its data (the tag removed, the padding not included).
struct Element<'a> {
    kind: u32,
    data: &'a [u8],
}

impl<'s> Reader<'s> {
    fn err(&self, var: Option<&str>, m: impl Into<String>) -> IdentError {
        let m = m.into();
        let m = match var {
            Some(v) if !v.is_empty() => format!("variable `{v}`: {m}"),
            _ => m,
        };
        IdentError::data(self.source, None, None, None, m)
    }

    fn u32_at(&self, b: &[u8]) -> u32 {
        let a = [b[0], b[1], b[2], b[3]];
        if self.big {
            u32::from_be_bytes(a)
        } else {
            u32::from_le_bytes(a)
        }
    }

    /// The next element of `bytes` at `*pos`, advancing `*pos` past it (and its padding to 8
    /// bytes, except after a compressed element, which MATLAB does not pad).
    fn element<'a>(
        &self,
        bytes: &'a [u8],
        pos: &mut usize,
        var: Option<&str>,
    ) -> Result<Element<'a>, IdentError> {
        let rest = &bytes[*pos..];
        if rest.len() < 8 {
            return Err(self.err(var, "truncated file (an element tag is cut off)"));
        }
        let first = self.u32_at(rest);
        if first >> 16 != 0 {
            // Small data element: type and size in the first 4 bytes, data in the next 4.
            let kind = first & 0xffff;
            let n = (first >> 16) as usize;
            if n > 4 {
                return Err(self.err(var, format!("malformed small element ({n} bytes)")));
            }
            *pos += 8;
            return Ok(Element {
                kind,
                data: &rest[4..4 + n],
            });
        }
        let n = self.u32_at(&rest[4..]) as usize;
        if rest.len() - 8 < n {
            return Err(self.err(
                var,
                format!(
                    "truncated file (an element of {n} bytes, {} left)",
                    rest.len() - 8
                ),
            ));
        }
        let padded = if first == MI_COMPRESSED {
            n
        } else {
            n.div_ceil(8) * 8
        };
        *pos += 8 + padded.min(rest.len() - 8);
        Ok(Element {
            kind: first,
            data: &rest[8..8 + n],
        })
    }

    fn top_level(&mut self, bytes: &[u8]) -> Result<(), IdentError> {
        let mut pos = 0;
        while pos < bytes.len() {
            // Trailing padding (fewer than a tag's bytes, all zero) ends the file.
            if bytes.len() - pos < 8 && bytes[pos..].iter().all(|&b| b == 0) {
                break;
            }
            let el = self.element(bytes, &mut pos, None)?;
            match el.kind {
                MI_MATRIX => self.matrix(el.data, None)?,
                MI_COMPRESSED => {
                    let limit = MAX_MAT_INFLATED_BYTES - self.inflated;
                    let inflated =
                        miniz_oxide::inflate::decompress_to_vec_zlib_with_limit(el.data, limit)
                            .map_err(|e| {
                                if matches!(
                                    e.status,
                                    miniz_oxide::inflate::TINFLStatus::HasMoreOutput
                                ) {
                                    self.err(
                                        None,
                                        format!(
                                            "the compressed variables inflate to more than {} MiB (the limit for a flight record)",
                                            MAX_MAT_INFLATED_BYTES >> 20
                                        ),
                                    )
                                } else {
                                    self.err(
                                        None,
                                        format!(
                                            "a compressed element does not inflate ({:?}): a damaged file?",
                                            e.status
                                        ),
                                    )
                                }
                            })?;
                    self.inflated += inflated.len();
                    let mut p = 0;
                    while p < inflated.len() {
                        let inner = self.element(&inflated, &mut p, None)?;
                        if inner.kind == MI_MATRIX {
                            self.matrix(inner.data, None)?;
                        }
                    }
                }
                // Anything else at the top level (none in MATLAB's files) is skipped.
                _ => {}
            }
        }
        Ok(())
    }

    /// A miMATRIX element's data; `prefix` is the struct path of a field (`s.`).
    fn matrix(&mut self, data: &[u8], field: Option<&str>) -> Result<(), IdentError> {
        if data.is_empty() {
            // An empty field of a struct.
            return Ok(());
        }
        let mut pos = 0;
        let flags = self.element(data, &mut pos, field)?;
        if flags.data.len() < 8 {
            return Err(self.err(field, "malformed array flags"));
        }
        let f = self.u32_at(flags.data);
        let class = f & 0xff;
        let complex = f & 0x0800 != 0;
        let dims_el = self.element(data, &mut pos, field)?;
        if dims_el.kind != MI_INT32
            || !dims_el.data.len().is_multiple_of(4)
            || dims_el.data.is_empty()
        {
            return Err(self.err(field, "malformed dimensions"));
        }
        let dims: Vec<usize> = dims_el
            .data
            .chunks_exact(4)
            .map(|c| self.u32_at(c) as i32)
            .map(|d| d.max(0) as usize)
            .collect();
        let name_el = self.element(data, &mut pos, field)?;
        let own = String::from_utf8_lossy(name_el.data).into_owned();
        let name = match field {
            Some(p) => p.to_string(),
            None => own,
        };
        let what = match class {
            1 => Some("a cell array"),
            3 => Some("an object"),
            4 => Some("a char array"),
            5 => Some("a sparse matrix"),
            2 | 6..=15 => None,
            _ => Some("an array of an unknown class"),
        };
        if let Some(w) = what {
            self.out.skipped.push((name, w.into()));
            return Ok(());
        }
        let count = dims
            .iter()
            .try_fold(1usize, |a, &d| a.checked_mul(d))
            .ok_or_else(|| self.err(Some(&name), "dimensions overflow"))?;
        if class == 2 {
            return self.structure(&data[pos..], &name, count);
        }
        if complex {
            self.out.skipped.push((name, "a complex array".into()));
            return Ok(());
        }
        if dims.len() != 2 {
            self.out
                .skipped
                .push((name, format!("a {}-D array", dims.len())));
            return Ok(());
        }
        let real = self.element(data, &mut pos, Some(&name))?;
        let values = self.numbers(&real, count, &name)?;
        self.out.arrays.push(MatArray {
            name,
            rows: dims[0],
            cols: dims[1],
            data: values,
        });
        Ok(())
    }

    fn structure(&mut self, data: &[u8], name: &str, count: usize) -> Result<(), IdentError> {
        let mut pos = 0;
        let len_el = self.element(data, &mut pos, Some(name))?;
        if len_el.data.len() < 4 {
            return Err(self.err(Some(name), "malformed struct field-name length"));
        }
        let len = self.u32_at(len_el.data) as usize;
        let names_el = self.element(data, &mut pos, Some(name))?;
        if len == 0 || !names_el.data.len().is_multiple_of(len) {
            return Err(self.err(Some(name), "malformed struct field names"));
        }
        if count != 1 {
            self.out.skipped.push((
                name.to_string(),
                format!("a struct array of {count} elements"),
            ));
            return Ok(());
        }
        let fields: Vec<String> = names_el
            .data
            .chunks_exact(len)
            .map(|c| {
                let end = c.iter().position(|&b| b == 0).unwrap_or(c.len());
                String::from_utf8_lossy(&c[..end]).into_owned()
            })
            .collect();
        for f in fields {
            let full = format!("{name}.{f}");
            let el = self.element(data, &mut pos, Some(&full))?;
            if el.kind != MI_MATRIX {
                return Err(self.err(Some(&full), "a struct field is not an array"));
            }
            self.matrix(el.data, Some(&full))?;
        }
        Ok(())
    }

    fn numbers(&self, el: &Element<'_>, count: usize, name: &str) -> Result<Vec<f64>, IdentError> {
        let size = match el.kind {
            MI_INT8 | MI_UINT8 => 1,
            MI_INT16 | MI_UINT16 => 2,
            MI_INT32 | MI_UINT32 | MI_SINGLE => 4,
            MI_DOUBLE | MI_INT64 | MI_UINT64 => 8,
            k => {
                return Err(self.err(
                    Some(name),
                    format!("the values are stored as data type {k}, which is not a number type"),
                ))
            }
        };
        if el.data.len() != count * size {
            return Err(self.err(
                Some(name),
                format!(
                    "{} bytes of values for {count} elements of {size} bytes",
                    el.data.len()
                ),
            ));
        }
        let big = self.big;
        let c = el.data.chunks_exact(size);
        macro_rules! conv {
            ($t:ty) => {
                c.map(|b| {
                    let a = b.try_into().expect("chunk of the type's size");
                    (if big {
                        <$t>::from_be_bytes(a)
                    } else {
                        <$t>::from_le_bytes(a)
                    }) as f64
                })
                .collect()
            };
        }
        Ok(match el.kind {
            MI_INT8 => conv!(i8),
            MI_UINT8 => conv!(u8),
            MI_INT16 => conv!(i16),
            MI_UINT16 => conv!(u16),
            MI_INT32 => conv!(i32),
            MI_UINT32 => conv!(u32),
            MI_SINGLE => conv!(f32),
            MI_INT64 => conv!(i64),
            MI_UINT64 => conv!(u64),
            _ => conv!(f64),
        })
    }
}

/// Reads one manoeuvre from a MAT-file: the time from variable `time_column` (column
/// `time_index`, 1-based, of a matrix variable), each [`ColumnSpec`] from its variable (and
/// [`ColumnSpec::index`]), converted to SI. The file is read with the cap of a CSV record.
///
/// Errors name the file, the variable and the cause: no such variable (the message lists
/// the numeric ones), a variable that is not a numeric array (a char array, a cell), a
/// matrix without an index or an index past its columns, columns of different lengths,
/// a value that is not finite or beyond [`crate::data::MAX_ABS_VALUE`] (with its 1-based
/// sample), non-increasing or irregular time, fewer than [`crate::MIN_SAMPLES`] samples, a
/// v7.3 file.
pub fn read_mat(
    path: &Path,
    time_column: &str,
    time_index: Option<usize>,
    columns: &[ColumnSpec],
) -> Result<crate::Manoeuvre, IdentError> {
    let file = path.display().to_string();
    let bytes = crate::data::read_capped(path, &file)?;
    read_mat_bytes(&file, &bytes, time_column, time_index, columns)
}

/// As [`read_mat`], from bytes already in memory; `source` names them in errors.
pub fn read_mat_bytes(
    source: &str,
    bytes: &[u8],
    time_column: &str,
    time_index: Option<usize>,
    columns: &[ColumnSpec],
) -> Result<crate::Manoeuvre, IdentError> {
    if bytes.len() as u64 > MAX_CSV_BYTES {
        return Err(crate::data::too_large(source));
    }
    check_columns(source, columns)?;
    let contents = read_mat_contents(source, bytes)?;
    let t = pick(source, &contents, time_column, time_index, 1.0)?;
    let mut vals = Vec::with_capacity(columns.len());
    for c in columns {
        let v = pick(source, &contents, &c.column, c.index, c.unit.si_factor())?;
        if v.len() != t.len() {
            return Err(IdentError::data(
                source,
                None,
                None,
                None,
                format!(
                    "variable `{}`: {} samples, but the time `{}` has {}",
                    label(&c.column, c.index),
                    v.len(),
                    label(time_column, time_index),
                    t.len()
                ),
            ));
        }
        vals.push(v);
    }
    crate::data::check_time(&t).map_err(|(i, m)| {
        IdentError::data(
            source,
            Some(&label(time_column, time_index)),
            Some(i + 1),
            None,
            m,
        )
    })?;
    assemble(source, t, columns, vals, "samples", None)
}

/// `data(:,3)` for a matrix column, `alpha` for a vector (MATLAB's notation).
fn label(var: &str, index: Option<usize>) -> String {
    match index {
        Some(j) => format!("{var}(:,{j})"),
        None => var.to_string(),
    }
}

/// The values of variable `var` (column `index` of a matrix), times `factor`.
fn pick(
    source: &str,
    contents: &MatContents,
    var: &str,
    index: Option<usize>,
    factor: f64,
) -> Result<Vec<f64>, IdentError> {
    let err = |m: String| {
        IdentError::data(
            source,
            None,
            None,
            None,
            format!("variable `{}`: {m}", label(var, index)),
        )
    };
    let Some(a) = contents.get(var) else {
        if let Some((_, what)) = contents.skipped.iter().find(|(n, _)| n == var) {
            return Err(err(format!("is {what}, not a real numeric matrix")));
        }
        return Err(err(format!(
            "no such numeric variable in the file (variables: {})",
            contents.names()
        )));
    };
    let raw: &[f64] = match index {
        None if a.is_vector() => &a.data,
        None => {
            return Err(err(format!(
                "is a {} x {} matrix: give the column with `index` (1 to {})",
                a.rows, a.cols, a.cols
            )))
        }
        Some(0) => {
            return Err(err(
                "`index` is 1-based (as in MATLAB): 0 is no column".into()
            ))
        }
        Some(j) if a.is_vector() && j == 1 => &a.data,
        Some(j) if a.is_vector() || j > a.cols => {
            let cols = if a.is_vector() { 1 } else { a.cols };
            return Err(err(format!(
                "index {j} is past the {cols} column(s) of the {} x {} array",
                a.rows, a.cols
            )));
        }
        Some(j) => a.column(j - 1),
    };
    let mut out = Vec::with_capacity(raw.len());
    for (i, &v) in raw.iter().enumerate() {
        check_value(v).map_err(|m| {
            IdentError::data(source, Some(&label(var, index)), Some(i + 1), None, m)
        })?;
        out.push(v * factor);
    }
    Ok(out)
}
