//! Reading text input: files decoded as UTF-8 (a leading byte-order mark is accepted, invalid
//! bytes are reported with their line and column) and CSV lines split into fields (RFC 4180
//! quoting: `"a, b"` is one field, `""` inside quotes is a quote).
use std::borrow::Cow;
use std::path::Path;

/// Why a text file could not be read.
#[derive(Debug, thiserror::Error)]
pub enum TextError {
    #[error("cannot read {file}: {source}")]
    Io {
        file: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{file}:{line}:{column}: the file is not valid UTF-8 (byte 0x{byte:02x}); fix: save it as UTF-8 text")]
    Utf8 {
        file: String,
        line: usize,
        column: usize,
        byte: u8,
    },
}

/// The UTF-8 byte-order mark some editors write at the start of a file.
const BOM: &[u8] = b"\xEF\xBB\xBF";

/// Reads a text file as UTF-8 (see [`decode`]).
pub fn read_text(path: &Path) -> Result<String, TextError> {
    let bytes = std::fs::read(path).map_err(|source| TextError::Io {
        file: path.display().to_string(),
        source,
    })?;
    decode(bytes, &path.display().to_string())
}

/// Decodes bytes as UTF-8, dropping a leading byte-order mark; `file` names the source in errors.
pub fn decode(mut bytes: Vec<u8>, file: &str) -> Result<String, TextError> {
    if bytes.starts_with(BOM) {
        bytes.drain(..BOM.len());
    }
    String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let b = e.as_bytes();
        let line_start = b[..at]
            .iter()
            .rposition(|&c| c == b'\n')
            .map_or(0, |p| p + 1);
        let column = String::from_utf8_lossy(&b[line_start..at]).chars().count() + 1;
        TextError::Utf8 {
            file: file.to_string(),
            line: b[..at].iter().filter(|&&c| c == b'\n').count() + 1,
            column,
            byte: b[at],
        }
    })
}

/// A CSV line that cannot be split: the 1-based field number and the problem.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("field {field}: {problem}")]
pub struct CsvLineError {
    pub field: usize,
    pub problem: String,
}

/// Splits one CSV line into fields, trimming spaces around unquoted fields. A field that starts
/// with `"` runs to the closing quote (commas inside it are data, `""` is a quote); only spaces
/// may follow it before the next comma.
pub fn split_fields(line: &str) -> Result<Vec<Cow<'_, str>>, CsvLineError> {
    let mut out = Vec::new();
    let mut rest = line;
    loop {
        let field = out.len() + 1;
        let trimmed = rest.trim_start();
        if let Some(quoted) = trimmed.strip_prefix('"') {
            let mut value = String::new();
            let mut chars = quoted.char_indices();
            let after = loop {
                match chars.next() {
                    None => {
                        return Err(CsvLineError {
                            field,
                            problem: "a quoted field has no closing quote".into(),
                        })
                    }
                    Some((i, '"')) => {
                        if quoted[i + 1..].starts_with('"') {
                            value.push('"');
                            chars.next();
                        } else {
                            break &quoted[i + 1..];
                        }
                    }
                    Some((_, c)) => value.push(c),
                }
            };
            let after = after.trim_start();
            out.push(Cow::Owned(value));
            match after.strip_prefix(',') {
                Some(r) => rest = r,
                None if after.is_empty() => return Ok(out),
                None => {
                    return Err(CsvLineError {
                        field,
                        problem: "text after the closing quote of a quoted field".into(),
                    })
                }
            }
        } else {
            match rest.find(',') {
                Some(p) => {
                    out.push(Cow::Borrowed(rest[..p].trim()));
                    rest = &rest[p + 1..];
                }
                None => {
                    out.push(Cow::Borrowed(rest.trim()));
                    return Ok(out);
                }
            }
        }
    }
}

/// A CSV field as written: quoted when it holds a comma, a quote or surrounding spaces.
pub fn quote_field(s: &str) -> Cow<'_, str> {
    if s.contains([',', '"']) || s.trim() != s {
        Cow::Owned(format!("\"{}\"", s.replace('"', "\"\"")))
    } else {
        Cow::Borrowed(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_plain_and_quoted() {
        let f = split_fields(" a , b,,\"c, d\" ,\"say \"\"hi\"\"\"").unwrap();
        assert_eq!(f, vec!["a", "b", "", "c, d", "say \"hi\""]);
        assert_eq!(split_fields("x").unwrap(), vec!["x"]);
        assert_eq!(split_fields("").unwrap(), vec![""]);
        assert_eq!(split_fields("a,").unwrap(), vec!["a", ""]);
        let e = split_fields("a,\"open").unwrap_err();
        assert_eq!(e.field, 2);
        assert!(split_fields("\"a\"b,c").is_err());
        for s in ["plain", "with, comma", "with \"quote\"", " padded "] {
            let line = format!("{},x", quote_field(s));
            assert_eq!(split_fields(&line).unwrap()[0], s);
        }
    }

    #[test]
    fn bom_and_bad_utf8() {
        assert_eq!(decode(b"\xEF\xBB\xBFa,b\n".to_vec(), "f").unwrap(), "a,b\n");
        let e = decode(b"ok\nab\xFFc\n".to_vec(), "f.csv").unwrap_err();
        let s = e.to_string();
        assert!(s.starts_with("f.csv:2:3:"), "{s}");
        assert!(s.contains("0xff") && s.contains("UTF-8"), "{s}");
    }
}
