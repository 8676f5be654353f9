//! The crate's one CSV dialect (RFC 4180): a field holding a comma, a double quote or a
//! line break is quoted, quotes doubled; every CSV the crate writes goes through
//! [`line`], and every CSV it reads through [`split`].

/// One CSV line (with its `\n`) of `fields`, each quoted where it needs to be.
pub fn line<S: AsRef<str>>(fields: impl IntoIterator<Item = S>) -> String {
    let mut out = String::new();
    for (i, f) in fields.into_iter().enumerate() {
        if i > 0 {
            out.push(',');
        }
        let f = f.as_ref();
        if f.contains([',', '"', '\n', '\r']) {
            out.push('"');
            out.push_str(&f.replace('"', "\"\""));
            out.push('"');
        } else {
            out.push_str(f);
        }
    }
    out.push('\n');
    out
}

/// The fields of one CSV line as [`line`] writes them (quotes honoured, doubled quotes
/// read as one).
pub fn split(line: &str) -> Vec<String> {
    let (mut out, mut cur, mut quoted) = (Vec::new(), String::new(), false);
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                cur.push('"');
                chars.next();
            }
            ('"', _) => quoted = !quoted,
            (',', false) => out.push(std::mem::take(&mut cur)),
            (c, _) => cur.push(c),
        }
    }
    out.push(cur);
    out
}

/// A metric value as CSV text: the shortest text that reads back as the same `f64`.
pub fn number(v: Option<f64>) -> String {
    v.map(|v| v.to_string()).unwrap_or_default()
}
