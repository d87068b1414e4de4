//! Identification files (IDENT.toml + CSV records) and the `aeroid identify` command.
