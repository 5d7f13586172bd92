//! The nesting of JSON and YAML text, bounded before a parser sees it
//! (docs/model.md §8, "Input files"). Parsers recurse per level: serde_json
//! stops at 128 levels, but YAML flow mappings nested 100 000 deep took the
//! YAML parser 33 s before its own limit of 128 refused them. One linear
//! pass here refuses them at once.

use std::fmt;

/// The deepest nesting of `[` and `{` a JSON or YAML input may have: far
/// above any file of the model (a scenario nests 5 levels, a map YAML 2) and
/// below the parsers' recursion limits of 128, so that this check, which
/// names the limit, is the one that refuses.
pub const MAX_NESTING: usize = 64;

/// Text nested deeper than the limit, and where (1-based, columns in
/// characters) the first bracket beyond the limit opens.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TooDeep {
    pub line: usize,
    pub column: usize,
    pub limit: usize,
}

impl fmt::Display for TooDeep {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "nested deeper than the limit of {} levels at line {}, column {}",
            self.limit, self.line, self.column
        )
    }
}

impl std::error::Error for TooDeep {}

#[derive(Clone, Copy, PartialEq)]
enum State {
    Plain,
    /// Inside "...", where a backslash escapes the next character (JSON and
    /// YAML alike).
    Double,
    /// Inside YAML's '...', where '' is a quote.
    Single,
    /// After a YAML `#` comment mark, up to the end of the line.
    Comment,
}

/// Refuses text in which `[` and `{` nest deeper than `limit`. Brackets in
/// quoted strings and YAML comments do not count. A quote opens a string
/// only where a scalar can start (after white space, `[`, `{`, `,` or `:`,
/// or at the start), and `#` starts a comment only after white space, so
/// that an apostrophe or a hash inside a plain YAML scalar (`it's`, `a#b`)
/// does not hide the brackets after it. YAML's block nesting by indentation
/// is not counted: it takes n²/2 bytes for n levels, which the size limit
/// bounds.
pub fn check_nesting(text: &str, limit: usize) -> Result<(), TooDeep> {
    let mut state = State::Plain;
    let mut depth = 0usize;
    let (mut line, mut column) = (1usize, 0usize);
    // The previous character in plain text; None at the start.
    let mut prev: Option<char> = None;
    let mut chars = text.chars().peekable();
    while let Some(c) = chars.next() {
        if c == '\n' {
            line += 1;
            column = 0;
        } else {
            column += 1;
        }
        match state {
            State::Plain => {
                let starts_scalar =
                    prev.is_none_or(|p| p.is_whitespace() || matches!(p, '[' | '{' | ',' | ':'));
                match c {
                    '[' | '{' => {
                        depth += 1;
                        if depth > limit {
                            return Err(TooDeep {
                                line,
                                column,
                                limit,
                            });
                        }
                    }
                    ']' | '}' => depth = depth.saturating_sub(1),
                    '"' if starts_scalar => state = State::Double,
                    '\'' if starts_scalar => state = State::Single,
                    '#' if prev.is_none_or(char::is_whitespace) => state = State::Comment,
                    _ => {}
                }
                prev = Some(c);
            }
            State::Double => match c {
                '\\' => {
                    // The escaped character, a line break included.
                    if chars.next() == Some('\n') {
                        line += 1;
                        column = 0;
                    } else {
                        column += 1;
                    }
                }
                '"' => state = State::Plain,
                _ => {}
            },
            State::Single => {
                if c == '\'' {
                    if chars.peek() == Some(&'\'') {
                        chars.next();
                        column += 1;
                    } else {
                        state = State::Plain;
                    }
                }
            }
            State::Comment => {
                if c == '\n' {
                    state = State::Plain;
                    prev = Some(c);
                }
            }
        }
        if state != State::Plain {
            // A string or comment ends as a scalar does: what follows it is
            // not the start of one.
            prev = Some('a');
        }
    }
    Ok(())
}
