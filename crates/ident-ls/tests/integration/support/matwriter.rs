//! A tiny MATLAB Level 5 MAT-file writer for the tests (v5 uncompressed, v7 compressed,
//! either byte order), written from the format description, independent of the reader.
//! Shared with the binary's tests (`#[path]`).

#![allow(dead_code)]

/// The values of a variable, in the type they are stored as.
pub enum Values {
    /// class double, stored as miDOUBLE.
    Double(Vec<f64>),
    /// class double, stored as miINT16 (what MATLAB does for small integral doubles).
    DoubleAsInt16(Vec<i16>),
    /// class single, stored as miSINGLE.
    Single(Vec<f32>),
    /// class int32, stored as miINT32.
    Int32(Vec<i32>),
    /// class uint8, stored as miUINT8.
    Uint8(Vec<u8>),
}

/// A variable of the file.
pub enum Var {
    /// A rows x cols numeric array, values column-major.
    Array {
        name: String,
        rows: usize,
        cols: usize,
        values: Values,
    },
    /// A 1 x 1 struct with the given fields.
    Struct { name: String, fields: Vec<Var> },
    /// A char row vector.
    Char { name: String, text: String },
}

impl Var {
    /// A column vector of doubles.
    pub fn column(name: &str, v: &[f64]) -> Var {
        Var::Array {
            name: name.into(),
            rows: v.len(),
            cols: 1,
            values: Values::Double(v.to_vec()),
        }
    }

    /// A matrix of doubles whose columns are `cols` (all of one length).
    pub fn matrix(name: &str, cols: &[Vec<f64>]) -> Var {
        Var::Array {
            name: name.into(),
            rows: cols[0].len(),
            cols: cols.len(),
            values: Values::Double(cols.concat()),
        }
    }

    fn name(&self) -> &str {
        match self {
            Var::Array { name, .. } | Var::Struct { name, .. } | Var::Char { name, .. } => name,
        }
    }
}

struct W {
    big: bool,
}

impl W {
    fn u32(&self, v: u32) -> [u8; 4] {
        if self.big {
            v.to_be_bytes()
        } else {
            v.to_le_bytes()
        }
    }

    /// A data element: tag, data, padding to 8 bytes; the small format when it fits.
    fn element(&self, out: &mut Vec<u8>, kind: u32, data: &[u8], small_ok: bool) {
        if small_ok && data.len() <= 4 {
            out.extend(self.u32(((data.len() as u32) << 16) | kind));
            let mut d = data.to_vec();
            d.resize(4, 0);
            out.extend(d);
            return;
        }
        out.extend(self.u32(kind));
        out.extend(self.u32(data.len() as u32));
        out.extend(data);
        while !out.len().is_multiple_of(8) {
            out.push(0);
        }
    }

    fn matrix(&self, var: &Var, name_in_file: &str) -> Vec<u8> {
        let mut body = Vec::new();
        let (class, dims) = match var {
            Var::Array {
                rows, cols, values, ..
            } => {
                let class = match values {
                    Values::Double(_) | Values::DoubleAsInt16(_) => 6,
                    Values::Single(_) => 7,
                    Values::Int32(_) => 12,
                    Values::Uint8(_) => 9,
                };
                (class, [*rows as u32, *cols as u32])
            }
            Var::Struct { .. } => (2, [1, 1]),
            Var::Char { text, .. } => (4, [1, text.len() as u32]),
        };
        let mut flags = Vec::new();
        flags.extend(self.u32(class));
        flags.extend(self.u32(0));
        self.element(&mut body, 6, &flags, false);
        let mut d = Vec::new();
        d.extend(self.u32(dims[0]));
        d.extend(self.u32(dims[1]));
        self.element(&mut body, 5, &d, false);
        self.element(&mut body, 1, name_in_file.as_bytes(), true);
        match var {
            Var::Array { values, .. } => {
                let (kind, bytes): (u32, Vec<u8>) = match values {
                    Values::Double(v) => (
                        9,
                        v.iter()
                            .flat_map(|x| {
                                if self.big {
                                    x.to_be_bytes()
                                } else {
                                    x.to_le_bytes()
                                }
                            })
                            .collect(),
                    ),
                    Values::DoubleAsInt16(v) => (
                        3,
                        v.iter()
                            .flat_map(|x| {
                                if self.big {
                                    x.to_be_bytes()
                                } else {
                                    x.to_le_bytes()
                                }
                            })
                            .collect(),
                    ),
                    Values::Single(v) => (
                        7,
                        v.iter()
                            .flat_map(|x| {
                                if self.big {
                                    x.to_be_bytes()
                                } else {
                                    x.to_le_bytes()
                                }
                            })
                            .collect(),
                    ),
                    Values::Int32(v) => (
                        5,
                        v.iter()
                            .flat_map(|x| {
                                if self.big {
                                    x.to_be_bytes()
                                } else {
                                    x.to_le_bytes()
                                }
                            })
                            .collect(),
                    ),
                    Values::Uint8(v) => (2, v.clone()),
                };
                self.element(&mut body, kind, &bytes, true);
            }
            Var::Struct { fields, .. } => {
                const LEN: usize = 32;
                self.element(&mut body, 5, &self.u32(LEN as u32), true);
                let mut names = Vec::new();
                for f in fields {
                    let mut n = f.name().as_bytes().to_vec();
                    n.resize(LEN, 0);
                    names.extend(n);
                }
                self.element(&mut body, 1, &names, false);
                for f in fields {
                    body.extend(self.matrix(f, ""));
                }
            }
            Var::Char { text, .. } => {
                let mut b = Vec::new();
                for c in text.encode_utf16() {
                    b.extend(if self.big {
                        c.to_be_bytes()
                    } else {
                        c.to_le_bytes()
                    });
                }
                self.element(&mut body, 4, &b, true);
            }
        }
        let mut out = Vec::new();
        self.element(&mut out, 14, &body, false);
        out
    }
}

/// The bytes of a MAT-file holding `vars`: v7 (each variable a zlib-compressed element) when
/// `compress`, else v5; big-endian when `big`.
pub fn mat_file(vars: &[Var], compress: bool, big: bool) -> Vec<u8> {
    let w = W { big };
    let mut out = Vec::new();
    let mut text =
        b"MATLAB 5.0 MAT-file, Platform: test, Created on: Tue Dec 15 00:00:00 2026".to_vec();
    text.resize(116, b' ');
    out.extend(text);
    out.extend([0u8; 8]);
    if big {
        out.extend(0x0100u16.to_be_bytes());
        out.extend(b"MI");
    } else {
        out.extend(0x0100u16.to_le_bytes());
        out.extend(b"IM");
    }
    for v in vars {
        let m = w.matrix(v, v.name());
        if compress {
            let z = miniz_oxide::deflate::compress_to_vec_zlib(&m, 6);
            out.extend(w.u32(15));
            out.extend(w.u32(z.len() as u32));
            out.extend(z);
        } else {
            out.extend(m);
        }
    }
    out
}
