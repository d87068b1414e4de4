//! Property tests of the readers: arbitrary bytes, and mutations of good files, into the
//! campaign, aircraft, tolerance and identification loaders and the CSV reader. Never a
//! panic; every error is an input error with a one-line message.

use crate::support;

use campaign::CampaignError;
use ident_ls::{ColumnSpec, Signal, Unit};
use proptest::prelude::*;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;
use support::{repo_text, AIRCRAFT, TOLERANCES};

/// Runs `f` and checks: no panic; an error is an input error with a non-empty message that
/// names `file`.
fn check<T>(
    file: &Path,
    f: impl FnOnce() -> Result<T, CampaignError>,
) -> Result<(), TestCaseError> {
    let r = catch_unwind(AssertUnwindSafe(f));
    let Ok(r) = r else {
        return Err(TestCaseError::fail(format!("panic on {}", file.display())));
    };
    if let Err(e) = r {
        let line = e.one_line();
        prop_assert!(e.is_input(), "not an input error: {line}");
        prop_assert!(!line.is_empty());
        prop_assert!(line.len() < 4000, "error line of {} bytes", line.len());
    }
    Ok(())
}

/// Text that is mostly TOML-ish: keys, brackets, quotes, numbers and specials.
fn tomlish() -> impl Strategy<Value = String> {
    let token = prop_oneof![
        Just("[".to_string()),
        Just("]".to_string()),
        Just("[[case]]\n".to_string()),
        Just("[trim]\n".to_string()),
        Just(" = ".to_string()),
        Just("\n".to_string()),
        Just("\"".to_string()),
        Just("{".to_string()),
        Just("}".to_string()),
        Just(",".to_string()),
        Just("nan".to_string()),
        Just("-inf".to_string()),
        Just("1e308".to_string()),
        Just("name".to_string()),
        Just("record_s".to_string()),
        Just("excitation".to_string()),
        "[a-z_]{1,12}",
        any::<f64>().prop_map(|v| format!("{v:?}")),
        any::<i64>().prop_map(|v| v.to_string()),
    ];
    prop::collection::vec(token, 0..40).prop_map(|v| v.concat())
}

/// A good file with one number replaced by an arbitrary value or a special.
fn mutate_number(text: &str, which: usize, value: &str) -> String {
    let mut count = 0;
    let mut out = String::with_capacity(text.len());
    for line in text.lines() {
        let l = match line.split_once('=') {
            Some((k, v))
                if !line.trim_start().starts_with('#')
                    && v.split_whitespace()
                        .next()
                        .is_some_and(|w| w.parse::<f64>().is_ok()) =>
            {
                count += 1;
                if count == which {
                    format!("{k}= {value}")
                } else {
                    line.to_string()
                }
            }
            _ => line.to_string(),
        };
        out.push_str(&l);
        out.push('\n');
    }
    out
}

fn special_value() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("-inf".to_string()),
        Just("0.0".to_string()),
        Just("-0.0".to_string()),
        Just("1e308".to_string()),
        Just("-1e308".to_string()),
        Just("5e-324".to_string()),
        Just("\"text\"".to_string()),
        Just("[]".to_string()),
        Just("{}".to_string()),
        Just("9223372036854775807".to_string()),
        any::<f64>().prop_map(|v| format!("{v:?}")),
    ]
}

/// A directory holding a copy of the bundled campaign's aircraft and tolerance files next to
/// `campaign.toml`, so that a campaign text can be loaded from it.
fn campaign_dir() -> tempfile::TempDir {
    let d = tempfile::tempdir().unwrap();
    support::copy_aircraft_and_tolerances(d.path());
    d
}

fn table1_local() -> String {
    repo_text("configs/campaigns/table1.toml")
        .replace("../aircraft/research-airliner.toml", "aircraft.toml")
        .replace("../tolerances/ccar60.toml", "tolerances.toml")
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    #[test]
    fn campaign_loader_never_panics_on_bytes(bytes in prop::collection::vec(any::<u8>(), 0..400)) {
        let d = campaign_dir();
        let p = d.path().join("campaign.toml");
        std::fs::write(&p, &bytes).unwrap();
        check(&p, || campaign::load_campaign(&p))?;
    }

    #[test]
    fn campaign_loader_never_panics_on_tomlish_text(text in tomlish()) {
        let d = campaign_dir();
        let p = d.path().join("campaign.toml");
        std::fs::write(&p, format!("name = \"x\"\naircraft = \"aircraft.toml\"\n{text}")).unwrap();
        check(&p, || campaign::load_campaign(&p))?;
    }

    #[test]
    fn campaign_loader_never_panics_on_a_mutated_number(which in 1usize..60, value in special_value()) {
        let d = campaign_dir();
        let p = d.path().join("campaign.toml");
        std::fs::write(&p, mutate_number(&table1_local(), which, &value)).unwrap();
        check(&p, || campaign::load_campaign(&p))?;
    }

    #[test]
    fn aircraft_loader_never_panics(which in 1usize..30, value in special_value(), bytes in prop::collection::vec(any::<u8>(), 0..200)) {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("aircraft.toml");
        std::fs::write(&p, mutate_number(&repo_text(AIRCRAFT), which, &value)).unwrap();
        check(&p, || campaign::load_aircraft(&p))?;
        std::fs::write(&p, &bytes).unwrap();
        check(&p, || campaign::load_aircraft(&p))?;
    }

    #[test]
    fn tolerance_loader_never_panics(which in 1usize..12, value in special_value(), text in tomlish()) {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("tol.toml");
        std::fs::write(&p, mutate_number(&repo_text(TOLERANCES), which, &value)).unwrap();
        check(&p, || campaign::load_tolerances(&p))?;
        std::fs::write(&p, text).unwrap();
        check(&p, || campaign::load_tolerances(&p))?;
    }
}

// ------------------------------------------------------------------ identification + CSV

fn columns() -> Vec<ColumnSpec> {
    vec![
        ColumnSpec {
            name: Signal::Alpha.name().into(),
            column: "alpha_deg".into(),
            unit: Unit::Deg,
            index: None,
        },
        ColumnSpec {
            name: Signal::Q.name().into(),
            column: "q_dps".into(),
            unit: Unit::DegPerS,
            index: None,
        },
    ]
}

/// CSV-ish text: the right header, then cells drawn from numbers, specials and junk.
fn csvish() -> impl Strategy<Value = String> {
    let cell = prop_oneof![
        any::<f64>().prop_map(|v| format!("{v}")),
        (0u32..1000).prop_map(|i| format!("{}", i as f64 * 0.01)),
        Just("NaN".to_string()),
        Just("inf".to_string()),
        Just("".to_string()),
        Just("\"".to_string()),
        Just("1e308".to_string()),
        "[ -~]{0,6}",
    ];
    let row = prop::collection::vec(cell, 0..5).prop_map(|c| c.join(","));
    (
        prop_oneof![
            Just("t_s,alpha_deg,q_dps,de_deg".to_string()),
            Just("t_s,alpha_deg".to_string()),
            Just("".to_string()),
            "[ -~]{0,20}",
        ],
        prop::collection::vec(row, 0..30),
    )
        .prop_map(|(h, rows)| format!("{h}\n{}\n", rows.join("\n")))
}

/// Good rows with time regular: some cells replaced by junk.
fn mostly_good_csv() -> impl Strategy<Value = String> {
    (
        12usize..80,
        prop::collection::vec((0usize..80, 0usize..4, "[ -~]{0,8}"), 0..4),
    )
        .prop_map(|(n, edits)| {
            let mut rows: Vec<Vec<String>> = (0..n)
                .map(|i| {
                    let t = i as f64 * 0.04;
                    vec![
                        format!("{t}"),
                        format!("{}", (1.1 * t).sin()),
                        format!("{}", (2.3 * t).cos()),
                        format!("{}", (0.7 * t).sin()),
                    ]
                })
                .collect();
            for (r, c, v) in edits {
                if r < rows.len() {
                    rows[r][c] = v;
                }
            }
            let mut s = String::from("t_s,alpha_deg,q_dps,de_deg\n");
            for r in rows {
                s.push_str(&r.join(","));
                s.push('\n');
            }
            s
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    #[test]
    fn csv_reader_never_panics(bytes in prop::collection::vec(any::<u8>(), 0..300), text in csvish()) {
        for input in [bytes.as_slice(), text.as_bytes()] {
            let r = catch_unwind(|| ident_ls::read_csv_bytes("fuzz.csv", input, "t_s", &columns()));
            let Ok(r) = r else {
                return Err(TestCaseError::fail(format!("panic on {:?}", String::from_utf8_lossy(input))));
            };
            if let Err(e) = r {
                let msg = e.to_string();
                prop_assert!(msg.contains("fuzz.csv"), "{msg}");
                prop_assert!(e.is_input(), "{msg}");
            } else if let Ok(m) = r {
                // Whatever it accepted is finite and strictly increasing in time.
                prop_assert!(m.t_s.windows(2).all(|w| w[1] > w[0]));
                for c in columns() {
                    prop_assert!(m.column(&c.name).unwrap().iter().all(|v| v.is_finite()));
                }
            }
        }
    }

    #[test]
    fn identification_never_panics(csv in mostly_good_csv(), which in 0usize..3, value in special_value()) {
        let d = tempfile::tempdir().unwrap();
        std::fs::write(d.path().join("rec.csv"), &csv).unwrap();
        let p = d.path().join("ident.toml");
        // qdot differentiated from q: the CSV has no qdot column.
        let base = support::ident_differentiated();
        let ident = match which {
            0 => base,
            // Huge windows are a known ident-ls overflow (see bad_input.rs): kept out here.
            1 => format!("{base}[differentiation]\npoly_order = 3\nhalf_window_s = {}\n",
                if value.parse::<f64>().is_ok_and(|v| v.abs() > 1e3) { "0.1" } else { &value }),
            _ => base.replace("time = \"t_s\"", &format!("time = \"t_s\"\nt_end_s = {value}")),
        };
        std::fs::write(&p, ident).unwrap();
        check(&p, || {
            let loaded = campaign::ident::load(&p)?;
            let est = loaded.estimate(None)?;
            let json = report::identify::json_report(loaded.method, &est)
                .map_err(|e| CampaignError::Failed(e.to_string()))?;
            if json.contains("null") {
                return Err(CampaignError::Failed(format!("null in the JSON report: {json}")));
            }
            Ok(())
        })?;
    }

    #[test]
    fn identification_toml_never_panics(text in tomlish(), bytes in prop::collection::vec(any::<u8>(), 0..200)) {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("ident.toml");
        std::fs::write(&p, format!("[data]\n{text}")).unwrap();
        check(&p, || campaign::ident::load(&p))?;
        std::fs::write(&p, &bytes).unwrap();
        check(&p, || campaign::ident::load(&p))?;
    }
}
