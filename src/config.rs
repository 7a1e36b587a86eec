//! `versor serve --config FILE.toml`: every `serve` flag from a TOML file, with the precedence
//! command line > environment (`VERSOR_…`) > file > built-in default.
//!
//! Nothing here names a flag: a key of the file is the long name of a flag of the command
//! (`max-concurrency`, or `max_concurrency`), and a value is given to the command only where
//! clap says the flag came from neither the command line nor the environment
//! ([`clap::ArgMatches::value_source`]). So a flag added to `ServeArgs` is configurable from the
//! file the moment it exists. The values are appended to the command line as `--name=value`
//! and the whole line is parsed again, so they are checked exactly as typed flags are.
//!
//! Values: a string, integer, float or boolean for a flag that takes one value (`true` turns a
//! switch such as `log-json` on; `false` leaves it off); an array for a repeatable flag
//! (`cors-allow-origin = ["https://a.example", "https://b.example"]`). An unknown key is an
//! error, as an unknown flag is.

use std::ffi::OsString;
use std::path::Path;

use clap::ArgAction;
use clap::parser::ValueSource;

/// The extra arguments that apply the file's `table` to `cmd`, whose parse of the actual
/// command line is `matches`.
///
/// # Errors
/// An unknown key, a value of an unusable type, or `config` itself in the file.
pub fn file_args(
    cmd: &clap::Command,
    matches: &clap::ArgMatches,
    table: &toml::Table,
) -> Result<Vec<OsString>, String> {
    let mut out = Vec::new();
    for (key, value) in table {
        let long = key.replace('_', "-");
        let Some(arg) = cmd.get_arguments().find(|a| a.get_long() == Some(long.as_str())) else {
            return Err(format!("unknown setting {key:?}: it is no flag of `versor serve`"));
        };
        if long == "config" {
            return Err("`config` cannot be set from the configuration file".to_owned());
        }
        let given = matches!(
            matches.value_source(arg.get_id().as_str()),
            Some(ValueSource::CommandLine | ValueSource::EnvVariable)
        );
        if given {
            continue;
        }
        let switch = matches!(arg.get_action(), ArgAction::SetTrue | ArgAction::SetFalse);
        let values: Vec<&toml::Value> = match value {
            toml::Value::Array(items) => items.iter().collect(),
            v => vec![v],
        };
        for v in values {
            let text = match v {
                toml::Value::String(s) => s.clone(),
                toml::Value::Integer(i) => i.to_string(),
                toml::Value::Float(f) => f.to_string(),
                toml::Value::Boolean(b) if switch => {
                    if *b {
                        out.push(OsString::from(format!("--{long}")));
                    }
                    continue;
                }
                toml::Value::Boolean(b) => b.to_string(),
                other => {
                    return Err(format!(
                        "setting {key:?}: a {} is not a flag value",
                        other.type_str()
                    ));
                }
            };
            out.push(OsString::from(format!("--{long}={text}")));
        }
    }
    Ok(out)
}

/// Reads a TOML configuration file.
///
/// # Errors
/// The file cannot be read or is not TOML.
pub fn read(path: &Path) -> Result<toml::Table, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read the configuration file {}: {e}", path.display()))?;
    text.parse::<toml::Table>().map_err(|e| format!("{}: {e}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::{Arg, Command};

    fn cmd() -> Command {
        Command::new("t")
            .arg(Arg::new("port").long("port").env("T_PORT_TEST_ONLY").default_value("1"))
            .arg(Arg::new("name").long("name"))
            .arg(Arg::new("verbose").long("verbose").action(ArgAction::SetTrue))
            .arg(Arg::new("origin").long("origin").action(ArgAction::Append))
            .arg(Arg::new("config").long("config"))
    }

    fn merged(argv: &[&str], file: &str) -> Result<clap::ArgMatches, String> {
        let table: toml::Table = file.parse().unwrap();
        let first = cmd().try_get_matches_from(argv).unwrap();
        let extra = file_args(&cmd(), &first, &table)?;
        let mut all: Vec<OsString> = argv.iter().map(OsString::from).collect();
        all.extend(extra);
        Ok(cmd().try_get_matches_from(all).unwrap())
    }

    #[test]
    fn the_file_fills_what_the_command_line_leaves() {
        let file = "port = 7\nname = \"from-file\"\nverbose = true\norigin = [\"a\", \"b\"]";
        let m = merged(&["t"], file).unwrap();
        assert_eq!(m.get_one::<String>("port").unwrap(), "7");
        assert_eq!(m.get_one::<String>("name").unwrap(), "from-file");
        assert!(m.get_flag("verbose"));
        let origins: Vec<&String> = m.get_many::<String>("origin").unwrap().collect();
        assert_eq!(origins, ["a", "b"]);
        // The command line wins, a repeatable flag included (its values replace the file's).
        let m = merged(&["t", "--port", "9", "--origin", "c"], file).unwrap();
        assert_eq!(m.get_one::<String>("port").unwrap(), "9");
        let origins: Vec<&String> = m.get_many::<String>("origin").unwrap().collect();
        assert_eq!(origins, ["c"]);
        // A switch set false in the file stays off; underscores name the same flag.
        let m = merged(&["t"], "verbose = false").unwrap();
        assert!(!m.get_flag("verbose"));
        assert!(merged(&["t"], "no_such = 1").unwrap_err().contains("no_such"));
        assert!(merged(&["t"], "config = \"x\"").is_err());
        assert!(merged(&["t"], "name = { a = 1 }").is_err());
    }
}
