//! Identification method names (`ls`, `output-error`, `ftr`, `iv`).

/// The method names aeroid knows.
pub const METHODS: [&str; 4] = ["ls", "output-error", "ftr", "iv"];

/// Checks a method name; the error text lists the known ones.
pub fn check_method_name(name: &str) -> Result<(), String> {
    if METHODS.contains(&name) {
        Ok(())
    } else {
        Err(format!(
            "unknown identification method `{name}` (methods: {})",
            METHODS.join(", ")
        ))
    }
}

/// Runs the named identification method on `manoeuvres`. `loaded` is the known loaded
/// excitation (used by closed-loop-aware methods; ignored by `ls`).
pub fn estimate(
    method: &str,
    manoeuvres: &[ident_ls::Manoeuvre],
    spec: &ident_ls::EstimationSpec,
    _loaded: Option<&[f64]>,
) -> Result<ident_ls::Estimates, String> {
    match method {
        "ls" => ident_ls::estimate(manoeuvres, spec).map_err(|e| e.to_string()),
        other => Err(format!("method `{other}` is not available yet")),
    }
}
