//! The contract a case must keep (docs/model.md §7): success, or one line
//! that names a scenario field, a flag, or a JSON syntax or read error; no
//! panic; no hang; and `validate` and `simulate` agree.

use std::collections::BTreeSet;
use std::time::Duration;

/// A case slower than this on an idle core is a failure (hang detection, not
/// a benchmark); see [`case_limit`].
pub const CASE_LIMIT: Duration = Duration::from_secs(5);

#[derive(Clone, Debug, PartialEq)]
pub enum Verdict {
    Accepted,
    /// The message the binary prints after `qosnav: error: `.
    Refused(String),
    Panicked(String),
}

#[derive(Debug)]
pub struct Outcome {
    pub validate: Verdict,
    pub simulate: Verdict,
    /// Loading and `World::new`.
    pub validate_time: Duration,
    pub elapsed: Duration,
}

/// What a refusal names.
#[derive(Clone, Debug, PartialEq)]
pub enum Named {
    /// A scenario field path: `obstacles[3].radius_m`.
    Field(String),
    /// A command-line flag: `--duration-s`.
    Flag(String),
    /// "malformed JSON at line L, column C: ..."
    Syntax,
    /// "cannot read FILE: ..."
    Io,
}

/// Parses a refusal: `PATH: reason` with PATH a field path whose names are
/// fields of the scenario or keys the file holds, `--flag: reason`, or one of
/// the whole-file errors. Anything else is not a message that names a field.
pub fn parse_refusal(message: &str, known: &BTreeSet<String>) -> Result<Named, String> {
    let bad = |why: &str| Err(format!("{why}: {message:?}"));
    if message.is_empty() || message.contains('\n') {
        return bad("not one line");
    }
    if let Some(rest) = message.strip_prefix("malformed JSON at line ") {
        let ok = rest.split_once(", column ").and_then(|(line, rest)| {
            let (column, reason) = rest.split_once(": ")?;
            (line.parse::<usize>().is_ok() && column.parse::<usize>().is_ok() && !reason.is_empty())
                .then_some(())
        });
        return ok.map_or_else(|| bad("malformed syntax error"), |()| Ok(Named::Syntax));
    }
    if let Some(rest) = message.strip_prefix("cannot read ") {
        return match rest.split_once(": ") {
            Some((file, reason)) if !file.is_empty() && !reason.is_empty() => Ok(Named::Io),
            _ => bad("malformed read error"),
        };
    }
    let Some((head, reason)) = message.split_once(": ") else {
        return bad("no `field: ` prefix");
    };
    if reason.trim().is_empty() {
        return bad("no reason after the field");
    }
    if let Some(flag) = head.strip_prefix("--") {
        return if !flag.is_empty() && flag.chars().all(|c| c.is_ascii_lowercase() || c == '-') {
            Ok(Named::Flag(head.to_string()))
        } else {
            bad("malformed flag")
        };
    }
    // name ( "." name | "[" digits "]" )*
    let mut rest = head;
    let mut first = true;
    while !rest.is_empty() {
        if let Some(r) = rest.strip_prefix('[') {
            let Some((digits, r)) = r.split_once(']') else {
                return bad("unclosed index");
            };
            if first || digits.is_empty() || !digits.chars().all(|c| c.is_ascii_digit()) {
                return bad("malformed index");
            }
            rest = r;
        } else {
            let r = if first {
                rest
            } else {
                match rest.strip_prefix('.') {
                    Some(r) => r,
                    None => return bad("malformed field path"),
                }
            };
            let end = r.find(['.', '[']).unwrap_or(r.len());
            let name = &r[..end];
            if !known.contains(name) {
                return bad(&format!(
                    "`{name}` is neither a scenario field nor a key of the file"
                ));
            }
            rest = &r[end..];
        }
        first = false;
    }
    if first {
        return bad("empty field path");
    }
    Ok(Named::Field(head.to_string()))
}

/// How a case that kept the contract ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Class {
    Accepted,
    Refused,
    /// Accepted by validate, refused by simulate for `--duration-s 60`.
    FlagRefused,
}

/// [`CASE_LIMIT`] stretched by the machine's load: on a machine shared with
/// other work a case gets a fraction of a core, and wall time grows with the
/// load while a hang stays infinite. Without a load figure (not Linux), the
/// bare limit.
pub fn case_limit() -> Duration {
    let load = std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<f64>().ok());
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get()) as f64;
    CASE_LIMIT.mul_f64(load.map_or(1.0, |l| (l / cores).max(1.0)))
}

/// Checks one outcome against the contract.
pub fn check(outcome: &Outcome, known: &BTreeSet<String>) -> Result<Class, String> {
    for (what, v) in [
        ("validate", &outcome.validate),
        ("simulate", &outcome.simulate),
    ] {
        if let Verdict::Panicked(p) = v {
            return Err(format!("{what} panicked: {p}"));
        }
        if let Verdict::Refused(m) = v {
            let named = parse_refusal(m, known).map_err(|e| format!("{what}: {e}"))?;
            if what == "validate" && matches!(named, Named::Flag(_)) {
                return Err(format!("validate names a flag: {m:?}"));
            }
        }
    }
    let limit = case_limit();
    if outcome.elapsed > limit {
        return Err(format!("took {:?}, over {limit:?}", outcome.elapsed));
    }
    match (&outcome.validate, &outcome.simulate) {
        (Verdict::Accepted, Verdict::Accepted) => Ok(Class::Accepted),
        (Verdict::Refused(a), Verdict::Refused(b)) if a == b => Ok(Class::Refused),
        (Verdict::Accepted, Verdict::Refused(m)) if m.starts_with("--duration-s: ") => {
            Ok(Class::FlagRefused)
        }
        (v, s) => Err(format!(
            "validate and simulate disagree: validate {v:?}, simulate {s:?}"
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn known() -> BTreeSet<String> {
        [
            "obstacles",
            "radius_m",
            "agvs",
            "count",
            "colour",
            "radio",
            "path_loss",
        ]
        .map(String::from)
        .into()
    }

    #[test]
    fn refusals_that_name_a_field_a_flag_or_the_file_parse() {
        let k = known();
        let field = |m: &str| parse_refusal(m, &k);
        assert_eq!(
            field("obstacles[3].radius_m: must be positive, got 0"),
            Ok(Named::Field("obstacles[3].radius_m".into()))
        );
        assert_eq!(
            field("agvs.colour: unknown field `colour`"),
            Ok(Named::Field("agvs.colour".into()))
        );
        assert_eq!(
            field("radio.path_loss: x"),
            Ok(Named::Field("radio.path_loss".into()))
        );
        assert_eq!(
            field("--duration-s: not whole"),
            Ok(Named::Flag("--duration-s".into()))
        );
        assert_eq!(
            field("malformed JSON at line 4, column 17: expected value"),
            Ok(Named::Syntax)
        );
        assert_eq!(
            field("cannot read a.json: stream did not contain valid UTF-8"),
            Ok(Named::Io)
        );
    }

    #[test]
    fn refusals_that_name_nothing_do_not_parse() {
        let k = known();
        for m in [
            "",
            "missing field `obstacles` (line 98, column 1)",
            "duplicate field `area` (line 16, column 8)",
            "invalid type: boolean `true`, expected struct Scenario (line 1, column 4)",
            "[0]: invalid type: map, expected a string",
            "agvs.: x",
            "agvs..count: x",
            "agvs.count:",
            "agvs.count: ",
            "agvs.speed: x",
            "obstacles[x]: x",
            "obstacles[]: x",
            "obstacles[3: x",
            "obstacles: a\nsecond line",
            "--Duration: x",
            "malformed JSON at line four, column 1: x",
            "malformed JSON at line 1, column 1: ",
            "cannot read : x",
        ] {
            assert!(parse_refusal(m, &k).is_err(), "{m:?} parsed");
        }
    }

    fn outcome(validate: Verdict, simulate: Verdict) -> Outcome {
        Outcome {
            validate,
            simulate,
            validate_time: Duration::ZERO,
            elapsed: Duration::ZERO,
        }
    }

    #[test]
    fn the_two_commands_must_agree_but_for_the_flag() {
        use Verdict::{Accepted, Panicked, Refused};
        let k = known();
        let no = |m: &str| Refused(m.to_string());
        let class = |v, s| check(&outcome(v, s), &k);
        assert_eq!(class(Accepted, Accepted), Ok(Class::Accepted));
        assert_eq!(
            class(no("agvs.count: x"), no("agvs.count: x")),
            Ok(Class::Refused)
        );
        assert_eq!(
            class(Accepted, no("--duration-s: x")),
            Ok(Class::FlagRefused)
        );
        assert!(class(Accepted, no("agvs.count: x")).is_err());
        assert!(class(no("agvs.count: x"), Accepted).is_err());
        assert!(class(no("agvs.count: x"), no("agvs.count: y")).is_err());
        assert!(class(no("--duration-s: x"), no("--duration-s: x")).is_err());
        assert!(class(Accepted, Panicked("boom".into())).is_err());
        assert!(class(Accepted, no("missing field `obstacles`")).is_err());
        let slow = Outcome {
            elapsed: case_limit() + Duration::from_secs(1),
            ..outcome(Accepted, Accepted)
        };
        assert!(check(&slow, &k).is_err());
    }
}
