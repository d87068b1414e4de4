//! MATLAB MAT-files as the records of an identification file: the ATTAS identifications give
//! bit-identical estimates when the same data come from a MAT-file written from the CSV
//! (vector variables in a v7 file, one matrix addressed by column index in a v5 file), and
//! the binary's errors on MAT-files are one line with exit status 2.

#[path = "../../../ident-ls/tests/integration/support/matwriter.rs"]
mod matwriter;

use crate::support;
use matwriter::{mat_file, Var};
use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The header and the columns of a CSV file, each value parsed as the CSV reader parses it.
fn csv_columns(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .unwrap()
        .split(',')
        .map(|h| h.trim().to_string())
        .collect();
    let mut cols = vec![Vec::new(); header.len()];
    for l in lines.filter(|l| !l.trim().is_empty()) {
        for (k, cell) in l.split(',').enumerate() {
            cols[k].push(cell.trim().parse::<f64>().unwrap());
        }
    }
    (header, cols)
}

const RECORDS: [&str; 2] = ["attas_elv1", "attas_elv2"];

/// Writes each ATTAS record as `NAME-vec.mat` (v7, one vector variable per CSV column, named
/// by its header) and `NAME-mat.mat` (v5, one matrix `data` of all the columns) into `dir`;
/// returns the CSV header.
fn write_mat_records(dir: &Path) -> Vec<String> {
    let mut header = Vec::new();
    for r in RECORDS {
        let (h, cols) = csv_columns(&repo().join(format!("tests/data/attas/{r}.csv")));
        let vars: Vec<Var> = h
            .iter()
            .zip(&cols)
            .map(|(n, c)| Var::column(n, c))
            .collect();
        std::fs::write(
            dir.join(format!("{r}-vec.mat")),
            mat_file(&vars, true, false),
        )
        .unwrap();
        std::fs::write(
            dir.join(format!("{r}-mat.mat")),
            mat_file(&[Var::matrix("data", &cols)], false, false),
        )
        .unwrap();
        header = h;
    }
    header
}

/// The identification file `config` with its CSV records replaced by the MAT-files of
/// `kind` (`vec` or `mat`); for `mat` every column (and the time) addressed as
/// `{ column = "data", index = k }`.
fn mat_config(config: &str, kind: &str, header: &[String]) -> String {
    let mut text = config.to_string();
    for r in RECORDS {
        text = text.replace(
            &format!("../../tests/data/attas/{r}.csv"),
            &format!("{r}-{kind}.mat"),
        );
    }
    if kind == "mat" {
        for (k, h) in header.iter().enumerate() {
            text = text
                .replace(
                    &format!("column = \"{h}\""),
                    &format!("column = \"data\", index = {}", k + 1),
                )
                .replace(
                    &format!("time = \"{h}\""),
                    &format!("time = {{ column = \"data\", index = {} }}", k + 1),
                );
        }
    }
    text
}

fn estimates_of(path: &Path) -> String {
    let loaded = campaign::ident::load(path).unwrap();
    let est = loaded.estimate(None).unwrap();
    format!(
        "{:?}",
        (
            &est.parameters,
            &est.equations,
            est.airspeed_ref_mps,
            &est.eigenvalues,
            est.warnings.len()
        )
    )
}

#[test]
fn attas_identifications_from_mat_files_give_bit_identical_estimates() {
    let dir = tempfile::tempdir().unwrap();
    let header = write_mat_records(dir.path());
    for config in [
        "attas-ls.toml",
        "attas-ls-az.toml",
        "attas-ls-vane.toml",
        "attas-oe.toml",
    ] {
        let csv_path = repo().join("configs/attas").join(config);
        let want = estimates_of(&csv_path);
        let text = std::fs::read_to_string(&csv_path).unwrap();
        for kind in ["vec", "mat"] {
            let t = mat_config(&text, kind, &header);
            assert!(!t.contains(".csv"), "{t}");
            let p = dir.path().join(format!("{kind}-{config}"));
            std::fs::write(&p, &t).unwrap();
            assert_eq!(estimates_of(&p), want, "{config} from the {kind} MAT-files");
        }
    }
    // The binary too: the same JSON estimates.
    let p = dir.path().join("mat-attas-ls.toml");
    let out = support::identify(&p, true, None).unwrap();
    let want = support::identify(&repo().join("configs/attas/attas-ls.toml"), true, None).unwrap();
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let w: serde_json::Value = serde_json::from_str(&want).unwrap();
    assert_eq!(v["parameters"], w["parameters"]);
}

#[test]
fn a_mat_file_error_is_one_line_naming_file_and_variable_with_exit_status_2() {
    let dir = tempfile::tempdir().unwrap();
    let header = write_mat_records(dir.path());
    let text = std::fs::read_to_string(repo().join("configs/attas/attas-ls.toml")).unwrap();
    let cases = [
        // A variable the file does not have.
        (
            mat_config(&text, "vec", &header).replace("\"alpha_deg\"", "\"aoa\""),
            "variable `aoa`: no such numeric variable",
        ),
        // A matrix column past the matrix.
        (
            mat_config(&text, "mat", &header).replace("index = 6,", "index = 60,"),
            "variable `data(:,60)`: index 60 is past the 15 column(s)",
        ),
        // A matrix without an index.
        (
            mat_config(&text, "mat", &header).replace(", index = 6,", ","),
            "x 15 matrix: give the column with `index` (1 to 15)",
        ),
    ];
    for (i, (t, want)) in cases.iter().enumerate() {
        let p = dir.path().join(format!("bad{i}.toml"));
        std::fs::write(&p, t).unwrap();
        let out = std::process::Command::new(support::BIN)
            .arg("identify")
            .arg(&p)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(err.contains(want), "{err}");
        assert!(err.contains("attas_elv1-"), "{err}");
    }
    // A v7.3 (HDF5) file.
    let mut h5 =
        b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: Tue Dec 15 2026 HDF5 schema 1.00 ."
            .to_vec();
    h5.resize(116, b' ');
    h5.extend([0u8; 8]);
    h5.extend(0x0200u16.to_le_bytes());
    h5.extend(b"IM");
    h5.resize(512, 0);
    h5.extend(b"\x89HDF\r\n\x1a\n");
    h5.resize(4096, 0);
    std::fs::write(dir.path().join("attas_elv1-vec.mat"), h5).unwrap();
    let p = dir.path().join("v73.toml");
    std::fs::write(&p, mat_config(&text, "vec", &header)).unwrap();
    let out = std::process::Command::new(support::BIN)
        .arg("identify")
        .arg(&p)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("MATLAB v7.3 (HDF5) files are not supported; save with -v7"),
        "{err}"
    );
}
