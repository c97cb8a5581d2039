//! dynsurf-input: what the project's TOML input files (scenarios, spreads, gain queries and
//! checks) share, so that every one reports a bad file the same way: a parse error shows the
//! offending line cut to an excerpt around its column (a line of megabytes is not printed
//! whole), and a walk over every number finds one that breaks a rule, with its dotted key.
//!
//! ```
//! let text = "dt = 0.001\n[dsc]\nk = [3.0, nan, 3.0]\n";
//! let value: toml::Value = toml::from_str(text).expect("valid TOML");
//! let bad = dynsurf_input::find_number(&value, "", &|x| !x.is_finite());
//! assert_eq!(bad.map(|(key, _)| key).as_deref(), Some("dsc.k[1]"));
//! ```

/// The first number anywhere in `value` (floats and integers, in key order) for which `bad`
/// holds, with its dotted key under `key` (`""` at the top).
pub fn find_number(
    value: &toml::Value,
    key: &str,
    bad: &dyn Fn(f64) -> bool,
) -> Option<(String, f64)> {
    match value {
        toml::Value::Float(x) if bad(*x) => Some((key.to_string(), *x)),
        toml::Value::Integer(i) if bad(*i as f64) => Some((key.to_string(), *i as f64)),
        toml::Value::Array(items) => items
            .iter()
            .enumerate()
            .find_map(|(i, v)| find_number(v, &format!("{key}[{i}]"), bad)),
        toml::Value::Table(t) => t.iter().find_map(|(k, v)| {
            let key = if key.is_empty() {
                k.clone()
            } else {
                format!("{key}.{k}")
            };
            find_number(v, &key, bad)
        }),
        _ => None,
    }
}

/// The most characters of the offending line a TOML error shows.
pub const EXCERPT_CHARS: usize = 160;

/// The message of a TOML parse error of `text`: the parser's message with the line, column
/// and at most [`EXCERPT_CHARS`] characters of the line around the column (a line of
/// megabytes is not printed whole).
pub fn toml_message(text: &str, err: &toml::de::Error) -> String {
    let message = err.message().trim_end();
    let Some(span) = err.span() else {
        return message.to_string();
    };
    let at = span.start.min(text.len());
    let at = (0..=at)
        .rev()
        .find(|&i| text.is_char_boundary(i))
        .unwrap_or(0);
    let line_start = text[..at].rfind('\n').map_or(0, |i| i + 1);
    let line_end = text[at..].find('\n').map_or(text.len(), |i| at + i);
    let line_no = text[..line_start].matches('\n').count() + 1;
    let line = text[line_start..line_end].trim_end_matches('\r');
    let column = text[line_start..at].chars().count();
    let chars: Vec<char> = line.chars().collect();
    let half = EXCERPT_CHARS / 2;
    let from = column.saturating_sub(half);
    let to = (from + EXCERPT_CHARS).min(chars.len());
    let from = to.saturating_sub(EXCERPT_CHARS).min(from);
    let mut excerpt: String = chars[from..to].iter().collect();
    let mut caret = column - from;
    if from > 0 {
        excerpt.insert_str(0, "...");
        caret += 3;
    }
    if to < chars.len() {
        excerpt.push_str("...");
    }
    format!(
        "line {line_no}, column {}: {message}\n  | {excerpt}\n  | {}^",
        column + 1,
        " ".repeat(caret)
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_toml_error_on_a_long_line_is_cut_around_the_column() {
        let text = format!("name = \"x\"\ndt = [{}oops]\n", "1.0, ".repeat(1_000_000));
        let err = toml::from_str::<toml::Table>(&text).expect_err("invalid");
        let m = toml_message(&text, &err);
        assert!(m.len() < 2 * EXCERPT_CHARS + 200, "{} characters", m.len());
        let lines: Vec<&str> = m.lines().collect();
        assert_eq!(lines.len(), 3, "{m}");
        assert!(lines[0].starts_with("line 2, column 5000007: "), "{m}");
        assert!(lines[1].starts_with("  | ...1.0, 1.0,") && lines[1].contains("oops"));
        // The caret is under the error column.
        let caret = lines[2].find('^').expect("caret");
        assert_eq!(&lines[1][caret..caret + 4], "oops", "{m}");
    }

    #[test]
    fn a_toml_error_on_a_short_line_shows_it_whole() {
        let text = "dt = oops\n";
        let err = toml::from_str::<toml::Table>(text).expect_err("invalid");
        let m = toml_message(text, &err);
        assert_eq!(
            m,
            format!(
                "line 1, column 6: {}\n  | dt = oops\n  |      ^",
                err.message().trim_end()
            )
        );
    }
}
