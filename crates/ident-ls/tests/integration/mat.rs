//! MATLAB MAT-files as records: v5 and v7 (compressed) written by the tests' own writer
//! (`support::matwriter`) read back value for value, and the errors of the reader.

use crate::support::matwriter::{mat_file, Values, Var};
use ident_ls::mat::{read_mat_bytes, read_mat_contents};
use ident_ls::{read_record, ColumnSpec, Signal, Unit};

const N: usize = 20;

fn time() -> Vec<f64> {
    (0..N).map(|i| i as f64 * 0.04).collect()
}

fn alpha_deg() -> Vec<f64> {
    (0..N).map(|i| 2.0 + 0.1 * (i as f64 * 0.3).sin()).collect()
}

fn q_dps() -> Vec<f64> {
    (0..N)
        .map(|i| -0.5 + 0.37 * (i as f64 * 0.7).cos())
        .collect()
}

fn canonical(signal: Signal, column: &str, unit: Unit, index: Option<usize>) -> ColumnSpec {
    ColumnSpec {
        index,
        ..ColumnSpec::canonical(signal, column, unit)
    }
}

fn vector_columns() -> Vec<ColumnSpec> {
    vec![
        canonical(Signal::Alpha, "alpha", Unit::Deg, None),
        canonical(Signal::Q, "q", Unit::DegPerS, None),
    ]
}

fn vector_file(compress: bool, big: bool) -> Vec<u8> {
    mat_file(
        &[
            Var::column("t", &time()),
            Var::column("alpha", &alpha_deg()),
            Var::column("q", &q_dps()),
        ],
        compress,
        big,
    )
}

fn assert_round_trip(m: &ident_ls::Manoeuvre) {
    assert_eq!(m.t_s, time());
    let deg = Unit::Deg.si_factor();
    let want: Vec<f64> = alpha_deg().iter().map(|v| v * deg).collect();
    assert_eq!(m.signal(Signal::Alpha).unwrap(), &want[..]);
    let want: Vec<f64> = q_dps()
        .iter()
        .map(|v| v * Unit::DegPerS.si_factor())
        .collect();
    assert_eq!(m.signal(Signal::Q).unwrap(), &want[..]);
}

#[test]
fn a_v5_file_gives_its_vector_variables_as_columns_value_for_value() {
    let bytes = vector_file(false, false);
    let m = read_mat_bytes("rec.mat", &bytes, "t", None, &vector_columns()).unwrap();
    assert_round_trip(&m);
    assert_eq!(m.name, "rec.mat");
}

#[test]
fn a_v7_compressed_file_reads_the_same_values_as_v5() {
    let bytes = vector_file(true, false);
    let m = read_mat_bytes("rec.mat", &bytes, "t", None, &vector_columns()).unwrap();
    assert_round_trip(&m);
}

#[test]
fn a_big_endian_file_reads_the_same_values() {
    for compress in [false, true] {
        let bytes = vector_file(compress, true);
        let m = read_mat_bytes("rec.mat", &bytes, "t", None, &vector_columns()).unwrap();
        assert_round_trip(&m);
    }
}

#[test]
fn a_matrix_variable_gives_its_columns_by_one_based_index() {
    for compress in [false, true] {
        let bytes = mat_file(
            &[Var::matrix("data", &[time(), q_dps(), alpha_deg()])],
            compress,
            false,
        );
        let cols = [
            canonical(Signal::Alpha, "data", Unit::Deg, Some(3)),
            canonical(Signal::Q, "data", Unit::DegPerS, Some(2)),
        ];
        let m = read_mat_bytes("rec.mat", &bytes, "data", Some(1), &cols).unwrap();
        assert_round_trip(&m);
    }
}

#[test]
fn single_integer_and_int16_stored_doubles_convert_to_f64() {
    let t: Vec<i32> = (0..N as i32).collect();
    let a: Vec<f32> = (0..N).map(|i| 0.25 * i as f32).collect();
    let q: Vec<i16> = (0..N as i16).map(|i| -3 * i).collect();
    let u: Vec<u8> = (0..N as u8).collect();
    let bytes = mat_file(
        &[
            Var::Array {
                name: "t".into(),
                rows: N,
                cols: 1,
                values: Values::Int32(t),
            },
            Var::Array {
                name: "alpha".into(),
                rows: 1,
                cols: N,
                values: Values::Single(a.clone()),
            },
            Var::Array {
                name: "q".into(),
                rows: N,
                cols: 1,
                values: Values::DoubleAsInt16(q.clone()),
            },
            Var::Array {
                name: "flag".into(),
                rows: N,
                cols: 1,
                values: Values::Uint8(u.clone()),
            },
        ],
        true,
        false,
    );
    let cols = [
        canonical(Signal::Alpha, "alpha", Unit::Rad, None),
        canonical(Signal::Q, "q", Unit::RadPerS, None),
        ColumnSpec::new("flag", "flag", Unit::parse("1").unwrap()),
    ];
    let m = read_mat_bytes("rec.mat", &bytes, "t", None, &cols).unwrap();
    assert_eq!(m.t_s, (0..N).map(|i| i as f64).collect::<Vec<_>>());
    let want: Vec<f64> = a.iter().map(|&v| v as f64).collect();
    assert_eq!(m.signal(Signal::Alpha).unwrap(), &want[..]);
    let want: Vec<f64> = q.iter().map(|&v| v as f64).collect();
    assert_eq!(m.signal(Signal::Q).unwrap(), &want[..]);
    let want: Vec<f64> = u.iter().map(|&v| v as f64).collect();
    assert_eq!(m.column("flag").unwrap(), &want[..]);
}

#[test]
fn struct_fields_are_columns_by_dotted_name() {
    let bytes = mat_file(
        &[
            Var::Char {
                name: "note".into(),
                text: "flight 12".into(),
            },
            Var::Struct {
                name: "fd".into(),
                fields: vec![
                    Var::column("t", &time()),
                    Var::Struct {
                        name: "air".into(),
                        fields: vec![Var::column("alpha", &alpha_deg())],
                    },
                    Var::matrix("rates", &[q_dps(), q_dps()]),
                ],
            },
        ],
        true,
        false,
    );
    let contents = read_mat_contents("rec.mat", &bytes).unwrap();
    let names: Vec<&str> = contents.arrays.iter().map(|a| a.name.as_str()).collect();
    assert_eq!(names, ["fd.t", "fd.air.alpha", "fd.rates"]);
    let cols = [
        canonical(Signal::Alpha, "fd.air.alpha", Unit::Deg, None),
        canonical(Signal::Q, "fd.rates", Unit::DegPerS, Some(2)),
    ];
    let m = read_mat_bytes("rec.mat", &bytes, "fd.t", None, &cols).unwrap();
    assert_round_trip(&m);
}

#[test]
fn read_record_dispatches_on_the_mat_extension_and_on_the_header() {
    let dir = std::env::temp_dir().join(format!("aeroid-mat-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bytes = vector_file(true, false);
    for name in ["rec.mat", "rec.MAT", "rec.dat"] {
        let p = dir.join(name);
        std::fs::write(&p, &bytes).unwrap();
        let m = read_record(&p, "t", None, &vector_columns()).unwrap();
        assert_round_trip(&m);
    }
    let p = dir.join("rec.csv");
    std::fs::write(&p, "t,alpha,q\n0,1,2\n").unwrap();
    let e = read_record(&p, "t", Some(1), &vector_columns()).unwrap_err();
    assert!(e.to_string().contains("`index`"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}

fn err(bytes: &[u8], time: &str, cols: &[ColumnSpec]) -> String {
    read_mat_bytes("rec.mat", bytes, time, None, cols)
        .unwrap_err()
        .to_string()
}

#[test]
fn a_v73_hdf5_file_is_refused_with_the_advice_to_save_with_v7() {
    let mut bytes =
        b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: Tue Dec 15 2026 HDF5 schema 1.00 ."
            .to_vec();
    bytes.resize(116, b' ');
    bytes.extend([0u8; 8]);
    bytes.extend(0x0200u16.to_le_bytes());
    bytes.extend(b"IM");
    bytes.resize(512, 0);
    bytes.extend(b"\x89HDF\r\n\x1a\n");
    bytes.resize(2048, 0);
    let e = err(&bytes, "t", &vector_columns());
    assert_eq!(
        e,
        "rec.mat: MATLAB v7.3 (HDF5) files are not supported; save with -v7"
    );
}

#[test]
fn a_missing_variable_is_named_with_the_variables_the_file_has() {
    let bytes = vector_file(false, false);
    let cols = [canonical(Signal::Alpha, "aoa", Unit::Deg, None)];
    let e = err(&bytes, "t", &cols);
    assert!(e.starts_with("rec.mat: variable `aoa`: no such"), "{e}");
    assert!(e.contains("t, alpha, q"), "{e}");
}

#[test]
fn a_matrix_without_index_or_with_one_past_its_columns_is_an_error_naming_it() {
    let bytes = mat_file(&[Var::matrix("data", &[time(), q_dps()])], false, false);
    let e = err(
        &bytes,
        "data",
        &[canonical(Signal::Q, "data", Unit::DegPerS, Some(2))],
    );
    assert!(e.contains("variable `data`: is a 20 x 2 matrix"), "{e}");
    let e = read_mat_bytes(
        "rec.mat",
        &bytes,
        "data",
        Some(1),
        &[canonical(Signal::Q, "data", Unit::DegPerS, Some(3))],
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("variable `data(:,3)`: index 3 is past"), "{e}");
    let e = read_mat_bytes(
        "rec.mat",
        &bytes,
        "data",
        Some(0),
        &[canonical(Signal::Q, "data", Unit::DegPerS, Some(2))],
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("1-based"), "{e}");
}

#[test]
fn a_char_variable_named_as_a_column_says_what_it_is() {
    let bytes = mat_file(
        &[
            Var::column("t", &time()),
            Var::Char {
                name: "alpha".into(),
                text: "deg".into(),
            },
        ],
        false,
        false,
    );
    let e = err(
        &bytes,
        "t",
        &[canonical(Signal::Alpha, "alpha", Unit::Deg, None)],
    );
    assert!(e.contains("variable `alpha`: is a char array"), "{e}");
}

#[test]
fn a_non_finite_value_is_named_by_variable_and_sample() {
    let mut a = alpha_deg();
    a[6] = f64::NAN;
    let bytes = mat_file(
        &[Var::column("t", &time()), Var::column("alpha", &a)],
        true,
        false,
    );
    let e = err(
        &bytes,
        "t",
        &[canonical(Signal::Alpha, "alpha", Unit::Deg, None)],
    );
    assert_eq!(
        e,
        "rec.mat: column `alpha`, sample 7: value NaN is not finite"
    );
}

#[test]
fn variables_of_different_lengths_and_bad_time_are_errors() {
    let bytes = mat_file(
        &[
            Var::column("t", &time()),
            Var::column("alpha", &alpha_deg()[..N - 1]),
        ],
        false,
        false,
    );
    let e = err(
        &bytes,
        "t",
        &[canonical(Signal::Alpha, "alpha", Unit::Deg, None)],
    );
    assert!(e.contains("19 samples, but the time `t` has 20"), "{e}");
    let mut t = time();
    t[4] = t[3];
    let bytes = mat_file(
        &[Var::column("t", &t), Var::column("alpha", &alpha_deg())],
        false,
        false,
    );
    let e = err(
        &bytes,
        "t",
        &[canonical(Signal::Alpha, "alpha", Unit::Deg, None)],
    );
    assert!(e.contains("column `t`, sample 5"), "{e}");
}

#[test]
fn truncated_damaged_and_foreign_files_are_errors_never_panics() {
    let bytes = vector_file(false, false);
    for cut in [0, 10, 127, 128, 131, 200, bytes.len() - 3] {
        let e = err(&bytes[..cut], "t", &vector_columns());
        assert!(e.starts_with("rec.mat: "), "{cut}: {e}");
    }
    let mut z = vector_file(true, false);
    let n = z.len();
    for b in &mut z[140..n - 8] {
        *b ^= 0x5a;
    }
    let e = err(&z, "t", &vector_columns());
    assert!(e.starts_with("rec.mat: "), "{e}");
    let e = err(b"t,alpha\n0,1\n", "t", &vector_columns());
    assert!(e.contains("not a MATLAB MAT-file"), "{e}");
    // Every prefix and a byte flipped anywhere: an error or a record, no panic.
    for cut in 0..bytes.len() {
        let _ = read_mat_bytes("rec.mat", &bytes[..cut], "t", None, &vector_columns());
    }
    for i in 128..bytes.len() {
        let mut b = bytes.clone();
        b[i] = 0xff;
        let _ = read_mat_bytes("rec.mat", &b, "t", None, &vector_columns());
    }
}
