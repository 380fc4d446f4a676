//! Where in a JSON text an error belongs. serde reports the position where
//! it noticed a problem, which for a value read through a buffer (an
//! internally tagged or flattened section) is the end of that section, and
//! for a syntax error it knows no field at all. These scanners read the
//! (already loaded, size-capped) text again: [`field_position`] finds the
//! line of a field by its path, [`context_at`] the field a syntax error
//! follows (a missing comma is reported after the field before it).

/// One step of a field path: a key or an array index.
#[derive(Debug, Clone, PartialEq)]
enum Segment {
    Key(String),
    Index(usize),
}

/// A path as [`serde_path_to_error`] prints it (`design.targets[2].t`);
/// None where it holds a step it could not name (`?`).
fn segments(path: &str) -> Option<Vec<Segment>> {
    let mut out = Vec::new();
    for part in path.split('.').filter(|p| !p.is_empty()) {
        let (key, mut rest) = part.split_at(part.find('[').unwrap_or(part.len()));
        if key == "?" {
            return None;
        }
        if !key.is_empty() {
            out.push(Segment::Key(key.to_string()));
        }
        while let Some(inner) = rest.strip_prefix('[') {
            let (index, tail) = inner.split_once(']')?;
            out.push(Segment::Index(index.parse().ok()?));
            rest = tail;
        }
    }
    Some(out)
}

/// A cursor over the text's bytes.
struct Scan<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl Scan<'_> {
    fn peek(&self) -> Option<u8> {
        self.bytes.get(self.at).copied()
    }

    fn skip_ws(&mut self) {
        while matches!(self.peek(), Some(b' ' | b'\t' | b'\n' | b'\r')) {
            self.at += 1;
        }
    }

    /// A string at the cursor (which is on its `"`), escapes decoded as far
    /// as a key comparison needs (`\"`, `\\`; others kept as written).
    fn string(&mut self) -> Option<String> {
        self.at += 1;
        let mut out = Vec::new();
        loop {
            match self.peek()? {
                b'"' => {
                    self.at += 1;
                    return String::from_utf8(out).ok();
                }
                b'\\' => {
                    let next = *self.bytes.get(self.at + 1)?;
                    if !matches!(next, b'"' | b'\\') {
                        out.push(b'\\');
                    }
                    out.push(next);
                    self.at += 2;
                }
                b => {
                    out.push(b);
                    self.at += 1;
                }
            }
        }
    }

    /// Skip one value (of any kind) at the cursor.
    fn skip_value(&mut self) -> Option<()> {
        self.skip_ws();
        match self.peek()? {
            b'"' => self.string().map(|_| ()),
            b'{' | b'[' => {
                let mut depth = 0usize;
                loop {
                    match self.peek()? {
                        b'"' => {
                            self.string()?;
                            continue;
                        }
                        b'{' | b'[' => depth += 1,
                        b'}' | b']' => {
                            depth -= 1;
                            if depth == 0 {
                                self.at += 1;
                                return Some(());
                            }
                        }
                        _ => {}
                    }
                    self.at += 1;
                }
            }
            _ => {
                while !matches!(self.peek(), None | Some(b',' | b'}' | b']')) {
                    self.at += 1;
                }
                Some(())
            }
        }
    }

    /// Follow `path` from the value at the cursor; the byte offset of the
    /// last step's key (of its value for an array element).
    fn find(&mut self, path: &[Segment]) -> Option<usize> {
        self.skip_ws();
        let (first, rest) = path.split_first()?;
        match (first, self.peek()?) {
            (Segment::Key(wanted), b'{') => {
                self.at += 1;
                loop {
                    self.skip_ws();
                    if self.peek()? != b'"' {
                        return None;
                    }
                    let key_at = self.at;
                    let key = self.string()?;
                    self.skip_ws();
                    if self.peek()? != b':' {
                        return None;
                    }
                    self.at += 1;
                    if key == *wanted {
                        return if rest.is_empty() {
                            Some(key_at)
                        } else {
                            self.find(rest)
                        };
                    }
                    self.skip_value()?;
                    self.skip_ws();
                    if self.peek()? != b',' {
                        return None;
                    }
                    self.at += 1;
                }
            }
            (Segment::Index(wanted), b'[') => {
                self.at += 1;
                for _ in 0..*wanted {
                    self.skip_value()?;
                    self.skip_ws();
                    if self.peek()? != b',' {
                        return None;
                    }
                    self.at += 1;
                }
                self.skip_ws();
                if rest.is_empty() {
                    Some(self.at)
                } else {
                    self.find(rest)
                }
            }
            _ => None,
        }
    }
}

/// 1-based (line, column) of a byte offset, the column in characters.
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let start = before.rfind('\n').map_or(0, |i| i + 1);
    (line, before[start..].chars().count() + 1)
}

/// Byte offset of a 1-based (line, column) as serde_json counts them (the
/// column in bytes), clamped to the text.
fn offset_of(text: &str, line: usize, column: usize) -> usize {
    let start: usize = text
        .split_inclusive('\n')
        .take(line.saturating_sub(1))
        .map(str::len)
        .sum();
    (start + column.saturating_sub(1)).min(text.len())
}

/// Where the field at `path` (`setup.friction.mu_k`, `design.targets[1]`)
/// is written: its key's line and column (an array element's own). None
/// when the text does not hold that path.
pub fn field_position(text: &str, path: &str) -> Option<(usize, usize)> {
    let path = segments(path)?;
    if path.is_empty() {
        return None;
    }
    let mut scan = Scan {
        bytes: text.as_bytes(),
        at: 0,
    };
    scan.find(&path).map(|at| line_column(text, at))
}

/// An open object or array while [`context_at`] reads.
struct Frame {
    /// Its own path.
    path: String,
    /// An object's last key; None for an array.
    key: Option<String>,
    /// An array's current element.
    index: usize,
}

impl Frame {
    /// The path of the field (or element) last started in it.
    fn last(&self) -> Option<String> {
        match &self.key {
            Some(k) if !k.is_empty() => Some(join(&self.path, k)),
            Some(_) => None,
            None => Some(format!("{}[{}]", self.path, self.index)),
        }
    }
}

/// The field a syntax error at (line, column) follows: the last key read in
/// the object the error is in, with that object's path (`setup.fv`), or the
/// array element (`design.targets[2]`). None before any key.
pub fn context_at(text: &str, line: usize, column: usize) -> Option<String> {
    let end = offset_of(text, line, column);
    let mut stack: Vec<Frame> = Vec::new();
    let mut scan = Scan {
        bytes: text.as_bytes(),
        at: 0,
    };
    let mut expecting_key = false;
    while scan.at < end {
        match scan.peek()? {
            b'"' => {
                let s = scan.string();
                if std::mem::take(&mut expecting_key) {
                    if let (Some(s), Some(top)) = (s, stack.last_mut()) {
                        top.key = Some(s);
                    }
                }
                continue;
            }
            open @ (b'{' | b'[') => {
                let path = stack.last().and_then(Frame::last).unwrap_or_default();
                let object = open == b'{';
                stack.push(Frame {
                    path,
                    key: object.then(String::new),
                    index: 0,
                });
                expecting_key = object;
            }
            b'}' | b']' => {
                stack.pop();
                expecting_key = false;
            }
            b',' => match stack.last_mut() {
                Some(top) if top.key.is_none() => top.index += 1,
                Some(_) => expecting_key = true,
                None => {}
            },
            _ => {}
        }
        scan.at += 1;
    }
    stack.last().and_then(Frame::last)
}

/// `parent.key`, or `parent[i]` for an element.
fn join(parent: &str, key: &str) -> String {
    if key.starts_with('[') || parent.is_empty() {
        format!("{parent}{key}")
    } else {
        format!("{parent}.{key}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = "{\n  \"name\": \"x\",\n  \"setup\": {\n    \"kind\": \"platform\",\n    \"friction\": {\"mu_k\": 0.1, \"mu_kk\": 1}\n  },\n  \"design\": {\"targets\": [{\"t\": 1}, {\"t\": 2,\n  \"v\": \"a\\\"b\"}]}\n}\n";

    #[test]
    fn a_field_is_found_by_its_path_on_its_own_line() {
        assert_eq!(field_position(TEXT, "setup.friction.mu_kk"), Some((5, 31)));
        assert_eq!(field_position(TEXT, "setup.kind"), Some((4, 5)));
        assert_eq!(field_position(TEXT, "design.targets[1].v"), Some((8, 3)));
        assert_eq!(field_position(TEXT, "design.targets[1]"), Some((7, 36)));
        assert_eq!(field_position(TEXT, "setup.nothing"), None);
        assert_eq!(field_position(TEXT, "setup.?"), None);
        assert_eq!(field_position(TEXT, ""), None);
    }

    #[test]
    fn a_syntax_error_names_the_field_before_it() {
        let missing_comma =
            "{\n  \"name\": \"x\",\n  \"shape\": {\"formula\": \"0.1\"}\n  \"duration\": 1\n}";
        assert_eq!(context_at(missing_comma, 4, 3).as_deref(), Some("shape"));
        let nested = "{\"setup\": {\n  \"fv\": 10\n  \"fr\": 1}}";
        assert_eq!(context_at(nested, 3, 3).as_deref(), Some("setup.fv"));
        let in_array = "{\"t\": [1, 2 3]}";
        assert_eq!(context_at(in_array, 1, 13).as_deref(), Some("t[1]"));
        assert_eq!(context_at("{ x", 1, 3), None);
    }
}
