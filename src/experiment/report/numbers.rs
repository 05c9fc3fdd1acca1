//! Numbers in report.md: one format per table column. A table cell holds its value as a token
//! ([`n`], [`pct`], [`ratio`]: the exact value and a suffix such as " %" or "×"); once the whole
//! report is written, [`resolve`] picks one format for every column (per suffix) from all its
//! values, and formats each token outside a table on its own.

/// Marks the start of a number token.
const START: char = '\u{1}';
/// Separates the value from the suffix.
const SEP: char = '\u{3}';
/// Marks the end of a number token.
const END: char = '\u{2}';

/// How a column's numbers are written.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NumFormat {
    /// Fixed point with this many decimals.
    Fixed(usize),
    /// Scientific notation with three significant digits ("1.23e-4").
    Scientific,
}

impl NumFormat {
    /// The format for a column holding `values`: integers as integers; fixed point with the
    /// decimals that give the smallest non-zero magnitude three significant digits, where that
    /// is at most 4 decimals and the largest magnitude is below 10⁶; else scientific.
    pub fn for_values(values: &[f64]) -> NumFormat {
        let v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
        if v.iter().all(|x| x.fract() == 0.0 && x.abs() < 1e15) {
            return NumFormat::Fixed(0);
        }
        let mags = v.iter().map(|x| x.abs()).filter(|x| *x > 0.0);
        let lo = mags.clone().fold(f64::INFINITY, f64::min);
        let hi = mags.fold(0.0, f64::max);
        if hi >= 1e6 {
            return NumFormat::Scientific;
        }
        let decimals = 2 - lo.log10().floor() as i32;
        if decimals > 4 {
            NumFormat::Scientific
        } else {
            NumFormat::Fixed(decimals.max(0) as usize)
        }
    }

    /// `x` in this format.
    pub fn write(self, x: f64) -> String {
        match self {
            NumFormat::Fixed(d) => format!("{x:.d$}"),
            NumFormat::Scientific => format!("{x:.2e}"),
        }
    }
}

fn token(v: Option<f64>, suffix: &str) -> String {
    match v {
        Some(x) if x.is_finite() => format!("{START}{x:e}{SEP}{suffix}{END}"),
        _ => "—".into(),
    }
}

/// A table cell holding a number ("—" for None or a non-finite value).
pub fn n(v: Option<f64>) -> String {
    token(v, "")
}

/// A table cell holding a share as a percentage ("12.5 %").
pub fn pct(v: Option<f64>) -> String {
    token(v.map(|x| x * 100.0), " %")
}

/// A table cell holding ours / theirs ("1.23×"); "—" when either is missing or theirs ≤ 0.
pub fn ratio(ours: Option<f64>, theirs: Option<f64>) -> String {
    match (ours, theirs) {
        (Some(a), Some(b)) if b > 0.0 && a.is_finite() => token(Some(a / b), "×"),
        _ => "—".into(),
    }
}

/// The tokens of a text: (byte range, value, suffix).
fn tokens(s: &str) -> Vec<(std::ops::Range<usize>, f64, String)> {
    let mut out = Vec::new();
    let mut from = 0;
    while let Some(a) = s[from..].find(START).map(|i| i + from) {
        let Some(b) = s[a..].find(END).map(|i| i + a) else {
            break;
        };
        let inner = &s[a + START.len_utf8()..b];
        let (v, suffix) = inner.split_once(SEP).unwrap_or((inner, ""));
        if let Ok(x) = v.parse::<f64>() {
            out.push((a..b + END.len_utf8(), x, suffix.to_string()));
        }
        from = b + END.len_utf8();
    }
    out
}

/// Replaces the tokens of `s`, each formatted by `fmt(value, suffix)`.
fn replace(s: &str, fmt: &dyn Fn(f64, &str) -> String) -> String {
    let mut out = String::with_capacity(s.len());
    let mut last = 0;
    for (r, x, suffix) in tokens(s) {
        out.push_str(&s[last..r.start]);
        out.push_str(&fmt(x, &suffix));
        out.push_str(&suffix);
        last = r.end;
    }
    out.push_str(&s[last..]);
    out
}

/// The cells of a Markdown table line (split at '|' not escaped as "\|").
fn cells(line: &str) -> Vec<(usize, usize)> {
    let b = line.as_bytes();
    let mut bounds = Vec::new();
    for i in 0..b.len() {
        if b[i] == b'|' && (i == 0 || b[i - 1] != b'\\') {
            bounds.push(i);
        }
    }
    bounds.windows(2).map(|w| (w[0] + 1, w[1])).collect()
}

/// Formats every number token of a report: within a table, one format per column and suffix
/// (chosen from all of that column's values); elsewhere each value on its own.
pub fn resolve(md: &str) -> String {
    let lines: Vec<&str> = md.split_inclusive('\n').collect();
    let mut out = String::with_capacity(md.len());
    let mut i = 0;
    while i < lines.len() {
        if !lines[i].starts_with('|') {
            out.push_str(&replace(lines[i], &|x, _| {
                NumFormat::for_values(&[x]).write(x)
            }));
            i += 1;
            continue;
        }
        let end = (i..lines.len())
            .find(|&j| !lines[j].starts_with('|'))
            .unwrap_or(lines.len());
        let table = &lines[i..end];
        let mut values: std::collections::HashMap<(usize, String), Vec<f64>> =
            std::collections::HashMap::new();
        for line in table {
            for (c, (a, b)) in cells(line).into_iter().enumerate() {
                for (_, x, suffix) in tokens(&line[a..b]) {
                    values.entry((c, suffix)).or_default().push(x);
                }
            }
        }
        let formats: std::collections::HashMap<(usize, String), NumFormat> = values
            .into_iter()
            .map(|(k, v)| (k, NumFormat::for_values(&v)))
            .collect();
        for line in table {
            let mut s = String::new();
            let mut last = 0;
            for (c, (a, b)) in cells(line).into_iter().enumerate() {
                s.push_str(&line[last..a]);
                s.push_str(&replace(&line[a..b], &|x, suffix| {
                    formats[&(c, suffix.to_string())].write(x)
                }));
                last = b;
            }
            s.push_str(&line[last..]);
            out.push_str(&s);
        }
        i = end;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_format_per_column() {
        let md = format!(
            "text {} and {}\n\n| a | b | c |\n|---|---|---|\n| {} | {} | {} |\n| {} | {} | {} |\n| {} | — | {} |\nafter {}\n",
            n(Some(0.000123)),
            pct(Some(0.5)),
            n(Some(1234.5)),
            pct(Some(0.00004)),
            ratio(Some(3.0), Some(2.0)),
            n(Some(0.0456)),
            pct(Some(0.25)),
            ratio(Some(1.0), Some(8.0)),
            n(Some(12.0)),
            n(None),
            n(Some(7.0))
        );
        let r = resolve(&md);
        assert!(!r.contains(START) && !r.contains(END), "{r}");
        let lines: Vec<&str> = r.lines().collect();
        assert_eq!(lines[0], "text 1.23e-4 and 50 %");
        // Column a spans 0.0456 … 1234.5: three significant digits of 0.0456 need 4 decimals.
        assert_eq!(lines[4], "| 1234.5000 | 4.00e-3 % | 1.500× |");
        assert_eq!(lines[5], "| 0.0456 | 2.50e1 % | 0.125× |");
        assert_eq!(lines[6], "| 12.0000 | — | — |");
        assert_eq!(lines[7], "after 7");
        assert_eq!(
            NumFormat::for_values(&[1.0, 25.0, 3e6]),
            NumFormat::Fixed(0)
        );
        assert_eq!(NumFormat::for_values(&[0.5, 3e6]), NumFormat::Scientific);
        assert_eq!(NumFormat::for_values(&[0.5, 12.25]), NumFormat::Fixed(3));
        assert_eq!(NumFormat::for_values(&[150.5, 1200.0]), NumFormat::Fixed(0));
        assert_eq!(NumFormat::for_values(&[0.0, 0.0]), NumFormat::Fixed(0));
        assert_eq!(n(Some(f64::NAN)), "—");
        assert_eq!(ratio(Some(1.0), Some(0.0)), "—");
    }
}
