//! CSV fields as RFC 4180 writes them: a field holding a comma, a double
//! quote or a line break is quoted, its quotes doubled. Every table that can
//! hold a string the user wrote (a sweep's `--set` values, a scenario's name)
//! goes through [`field`].

use std::borrow::Cow;

/// `text` as one CSV field.
pub fn field(text: &str) -> Cow<'_, str> {
    if text.contains([',', '"', '\r', '\n']) {
        Cow::Owned(format!("\"{}\"", text.replace('"', "\"\"")))
    } else {
        Cow::Borrowed(text)
    }
}

#[cfg(test)]
mod tests {
    use super::field;

    #[test]
    fn only_fields_that_need_it_are_quoted() {
        assert_eq!(field("1.3"), "1.3");
        assert_eq!(field(""), "");
        assert_eq!(field("a,b"), "\"a,b\"");
        assert_eq!(field("\"a,b\""), "\"\"\"a,b\"\"\"");
        assert_eq!(field("say \"hi\""), "\"say \"\"hi\"\"\"");
        assert_eq!(field("two\nlines"), "\"two\nlines\"");
    }
}
