//! Escaping for the three places the report puts text: element content, attribute values
//! (always double-quoted) and JSON inside `<script type="application/json">`.

/// Appends `s` as element content: `&`, `<`, `>` escaped.
pub fn push_text(out: &mut String, s: &str) {
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            c => out.push(c),
        }
    }
}

/// Appends `s` as a double-quoted attribute value: `&`, `<`, `>`, `"`, `'` escaped.
pub fn push_attr(out: &mut String, s: &str) {
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
}

/// `s` as element content.
pub fn text(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    push_text(&mut out, s);
    out
}

/// `s` as an attribute value.
pub fn attr(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    push_attr(&mut out, s);
    out
}

/// A JSON value as the content of a `<script type="application/json">` element: `<`, `>`
/// and `&` written as `\u003c`, `\u003e`, `\u0026` (inside JSON strings, the only place
/// they can occur), so no `</script>` or `<!--` can end or change the element, and the
/// text still parses to the same value with `JSON.parse`. U+2028 and U+2029 likewise.
pub fn script_json(v: &serde_json::Value) -> String {
    let s = v.to_string();
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '<' => out.push_str("\\u003c"),
            '>' => out.push_str("\\u003e"),
            '&' => out.push_str("\\u0026"),
            '\u{2028}' => out.push_str("\\u2028"),
            '\u{2029}' => out.push_str("\\u2029"),
            c => out.push(c),
        }
    }
    out
}

/// A string as an HTML `id` token: ASCII letters, digits, `-` and `_` kept, anything else
/// as `-`; prefixed so it starts with a letter.
pub fn id(prefix: &str, s: &str) -> String {
    let body: String = s
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '-'
            }
        })
        .collect();
    format!("{prefix}{body}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_and_attributes() {
        let s = r#"a < b && c > "d" 'e' </script>"#;
        assert_eq!(
            text(s),
            "a &lt; b &amp;&amp; c &gt; \"d\" 'e' &lt;/script&gt;"
        );
        assert_eq!(
            attr(s),
            "a &lt; b &amp;&amp; c &gt; &quot;d&quot; &#39;e&#39; &lt;/script&gt;"
        );
        assert_eq!(text("λ·Tr C ≤ 3"), "λ·Tr C ≤ 3");
    }

    #[test]
    fn script_json_round_trips_and_cannot_close_the_element() {
        let v = serde_json::json!({
            "spec": "name = \"x\" # </script><script>alert(1)</script> <!-- & \u{2028}",
            "n": [1.5, -2e-300, null],
        });
        let s = script_json(&v);
        assert!(
            !s.contains('<') && !s.contains('>') && !s.contains('&'),
            "{s}"
        );
        let back: serde_json::Value = serde_json::from_str(&s).unwrap();
        assert_eq!(back, v);
    }

    #[test]
    fn ids() {
        assert_eq!(id("t-", "zone boundaries/1"), "t-zone-boundaries-1");
    }
}
