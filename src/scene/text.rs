//! Text of OBJ and MTL files as exporters write it: decoding (UTF-8 with or without a byte-order
//! mark, anything else read with replacement characters and a warning; UTF-16 refused) and
//! logical lines (LF, CRLF or lone CR endings, a BOM at a line's start dropped, `#` comments cut,
//! a trailing `\` joining the next line), each with the number of its first physical line.

/// The UTF-8 byte-order mark as a char.
const BOM: char = '\u{feff}';

/// Decodes a file's bytes. Invalid UTF-8 is replaced (U+FFFD) and named in a warning pushed to
/// `warnings`; UTF-16 (recognised by its byte-order mark) is refused.
pub fn decode(bytes: &[u8], origin: &str, warnings: &mut Vec<String>) -> anyhow::Result<String> {
    if bytes.starts_with(&[0xFF, 0xFE]) || bytes.starts_with(&[0xFE, 0xFF]) {
        anyhow::bail!(
            "{origin}: the file is UTF-16 text; expected UTF-8 or ASCII (re-save it as UTF-8)"
        );
    }
    match std::str::from_utf8(bytes) {
        Ok(s) => Ok(s.to_string()),
        Err(e) => {
            let line = bytes[..e.valid_up_to()]
                .iter()
                .filter(|&&b| b == b'\n')
                .count()
                + 1;
            warnings.push(format!(
                "{origin}:{line}: the file is not valid UTF-8 (first bad byte at offset {}); \
                 read with replacement characters",
                e.valid_up_to()
            ));
            Ok(String::from_utf8_lossy(bytes).into_owned())
        }
    }
}

/// One logical line: its first physical line number (1-based) and its text without comment,
/// line ending or byte-order mark.
#[derive(Clone, Debug, PartialEq)]
pub struct Line<'a> {
    /// Line number of the first physical line.
    pub no: usize,
    /// Text (a continued line is joined with single spaces).
    pub text: std::borrow::Cow<'a, str>,
}

impl Line<'_> {
    /// The statement keyword and the rest of the line (trimmed; tabs count as spaces).
    pub fn split(&self) -> Option<(&str, &str)> {
        let t = self.text.trim();
        if t.is_empty() {
            return None;
        }
        Some(match t.split_once(char::is_whitespace) {
            Some((k, rest)) => (k, rest.trim()),
            None => (t, ""),
        })
    }
}

/// Splits on LF, CRLF and lone CR.
fn physical_lines(text: &str) -> impl Iterator<Item = &str> {
    let mut rest = Some(text);
    std::iter::from_fn(move || {
        let s = rest?;
        match s.find(['\n', '\r']) {
            Some(i) => {
                let skip = if s[i..].starts_with("\r\n") { 2 } else { 1 };
                rest = Some(&s[i + skip..]);
                Some(&s[..i])
            }
            None => {
                rest = None;
                (!s.is_empty()).then_some(s)
            }
        }
    })
}

/// Drops a leading byte-order mark and a `#` comment.
fn clean(line: &str) -> &str {
    let line = line.trim_start_matches(BOM);
    match line.find('#') {
        Some(i) => &line[..i],
        None => line,
    }
}

/// The logical lines of `text`.
pub fn lines(text: &str) -> Vec<Line<'_>> {
    let mut out = Vec::new();
    let mut pending: Option<(usize, String)> = None;
    for (i, raw) in physical_lines(text).enumerate() {
        let no = i + 1;
        let body = clean(raw);
        let trimmed = body.trim_end();
        let (piece, continues) = match trimmed.strip_suffix('\\') {
            Some(head) => (head, true),
            None => (body, false),
        };
        match (&mut pending, continues) {
            (Some((_, acc)), true) => {
                acc.push(' ');
                acc.push_str(piece);
            }
            (Some(_), false) => {
                let (first, mut acc) = pending.take().expect("pending");
                acc.push(' ');
                acc.push_str(piece);
                out.push(Line {
                    no: first,
                    text: acc.into(),
                });
            }
            (None, true) => pending = Some((no, piece.to_string())),
            (None, false) => out.push(Line {
                no,
                text: piece.into(),
            }),
        }
    }
    if let Some((no, acc)) = pending {
        out.push(Line {
            no,
            text: acc.into(),
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn texts(s: &str) -> Vec<(usize, String)> {
        lines(s)
            .into_iter()
            .map(|l| (l.no, l.text.trim().to_string()))
            .collect()
    }

    #[test]
    fn endings_bom_comments_and_continuations() {
        assert_eq!(
            texts("\u{feff}v 1 2 3\r\nv 4\t5 6 # c\rf 1 \\\n 2 3\n#x\n"),
            [
                (1, "v 1 2 3".into()),
                (2, "v 4\t5 6".into()),
                (3, "f 1   2 3".into()),
                (5, String::new())
            ]
        );
        let l = &lines("usemtl\tred  paint \n")[0];
        assert_eq!(l.split(), Some(("usemtl", "red  paint")));
    }

    #[test]
    fn utf16_is_refused_and_latin1_warned() {
        let mut w = Vec::new();
        assert!(decode(&[0xFF, 0xFE, b'v', 0], "a.obj", &mut w).is_err());
        let s = decode(b"v 1 2 3\nnewmtl caf\xe9\n", "a.mtl", &mut w).unwrap();
        assert!(s.contains("caf\u{fffd}"));
        assert!(w[0].starts_with("a.mtl:2:"), "{w:?}");
    }
}
