//! Where things are in a RON source: a small parser that keeps only the structure
//! (structs, sequences, maps, scalars) with byte spans, so that a validation error on
//! `bodies[1].mesh.radius` can point at its line and column, and a parse error at a line and
//! column can say which field it is in.

use std::fmt;

/// One step of a path into the scene.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Seg {
    /// A struct field, by name.
    Field(String),
    /// A list element, by index.
    Index(usize),
    /// A map entry, by key.
    Key(String),
}

/// One problem with a scene, at a field (found by validation, or by spawning what validation
/// cannot see, such as a mesh cut).
#[derive(Clone, Debug, PartialEq)]
pub struct Issue {
    /// Where in the scene.
    pub path: FieldPath,
    /// What is wrong, and what would be right.
    pub message: String,
}

/// A path like `bodies[0].mesh.radius`.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct FieldPath(pub Vec<Seg>);

impl FieldPath {
    /// The path of the whole scene.
    pub fn root() -> Self {
        Self(Vec::new())
    }

    /// This path's field `name`.
    pub fn field(&self, name: &str) -> Self {
        let mut p = self.clone();
        p.0.push(Seg::Field(name.to_string()));
        p
    }

    /// This path's element `i`.
    pub fn index(&self, i: usize) -> Self {
        let mut p = self.clone();
        p.0.push(Seg::Index(i));
        p
    }

    /// This path's map entry `k`.
    pub fn key(&self, k: &str) -> Self {
        let mut p = self.clone();
        p.0.push(Seg::Key(k.to_string()));
        p
    }
}

impl fmt::Display for FieldPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut first = true;
        for s in &self.0 {
            match s {
                Seg::Field(n) => {
                    if !first {
                        write!(f, ".")?;
                    }
                    write!(f, "{n}")?;
                }
                Seg::Index(i) => write!(f, "[{i}]")?,
                Seg::Key(k) => write!(f, "[\"{k}\"]")?,
            }
            first = false;
        }
        if first {
            write!(f, "(scene)")?;
        }
        Ok(())
    }
}

#[derive(Debug)]
enum Kind {
    Scalar,
    Struct(Vec<(String, Node)>),
    Seq(Vec<Node>),
    Map(Vec<(String, Node)>),
}

#[derive(Debug)]
struct Node {
    start: usize,
    end: usize,
    kind: Kind,
}

/// Deepest bracket nesting a scene may have. Real scenes nest under ten levels; the
/// structure parser and the deserializer recurse once per level, and 50,000 levels
/// overflowed the stack (an abort, not an error).
pub const MAX_NESTING: usize = 100;

/// What the lexical check found wrong, at a byte offset.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LexError {
    /// Byte offset in the file.
    pub offset: usize,
    /// What is wrong.
    pub message: String,
}

/// Checks what a parser reports far from its cause: a string or block comment that is
/// never closed (reported where it starts, not where the parser gave up, maybe many lines
/// on), and brackets nested deeper than [`MAX_NESTING`] (reported at the first bracket too
/// deep). Strings may be ordinary (`"..."` with escapes), raw (`r#"..."#`) or characters
/// (`'c'`); block comments nest, as in RON.
pub fn lexical_check(src: &str) -> Result<(), LexError> {
    let s = src.as_bytes();
    let mut i = 0;
    let mut depth = 0usize;
    let unclosed = |offset: usize, what: &str| LexError {
        offset,
        message: format!("{what} starts here and is never closed"),
    };
    while i < s.len() {
        match s[i] {
            b'/' if s.get(i + 1) == Some(&b'/') => {
                while i < s.len() && s[i] != b'\n' {
                    i += 1;
                }
            }
            b'/' if s.get(i + 1) == Some(&b'*') => {
                let start = i;
                let mut level = 0;
                loop {
                    if i >= s.len() {
                        return Err(unclosed(start, "a block comment (/*)"));
                    }
                    if s[i..].starts_with(b"/*") {
                        level += 1;
                        i += 2;
                    } else if s[i..].starts_with(b"*/") {
                        level -= 1;
                        i += 2;
                        if level == 0 {
                            break;
                        }
                    } else {
                        i += 1;
                    }
                }
            }
            b'r' if matches!(s.get(i + 1), Some(b'"') | Some(b'#'))
                && (i == 0 || !(s[i - 1].is_ascii_alphanumeric() || s[i - 1] == b'_')) =>
            {
                let start = i;
                let hashes = s[i + 1..].iter().take_while(|c| **c == b'#').count();
                if s.get(i + 1 + hashes) != Some(&b'"') {
                    // `r#ident`, a raw identifier.
                    i += 1 + hashes;
                    continue;
                }
                i += 2 + hashes;
                loop {
                    if i >= s.len() {
                        return Err(unclosed(start, "a raw string"));
                    }
                    let closes =
                        s.len() > i + hashes && s[i + 1..=i + hashes].iter().all(|c| *c == b'#');
                    if s[i] == b'"' && closes {
                        i += 1 + hashes;
                        break;
                    }
                    i += 1;
                }
            }
            quote @ (b'"' | b'\'') => {
                let start = i;
                i += 1;
                loop {
                    match s.get(i) {
                        None => {
                            let what = if quote == b'"' {
                                "a string (\")"
                            } else {
                                "a character (')"
                            };
                            return Err(unclosed(start, what));
                        }
                        // Scene strings are names and paths: one line. A line end inside
                        // one almost always means its closing quote is missing, and the
                        // parser, pairing the quotes that follow, would only complain lines
                        // later. (A raw string r"..." may span lines.)
                        Some(b'\n') => {
                            return Err(LexError {
                                offset: start,
                                message: "a string starts here and runs past the end of its line: is its closing quote missing? (use a raw string r\"...\" for text over several lines)".into(),
                            });
                        }
                        Some(b'\\') => i += 2,
                        Some(c) if *c == quote => {
                            i += 1;
                            break;
                        }
                        Some(_) => i += 1,
                    }
                }
            }
            b'(' | b'[' | b'{' => {
                depth += 1;
                if depth > MAX_NESTING {
                    return Err(LexError {
                        offset: i,
                        message: format!(
                            "brackets nest more than {MAX_NESTING} levels deep here (a scene needs under ten)"
                        ),
                    });
                }
                i += 1;
            }
            b')' | b']' | b'}' => {
                depth = depth.saturating_sub(1);
                i += 1;
            }
            _ => i += 1,
        }
    }
    Ok(())
}

/// 1-based line and column of byte `offset` in `src` (columns count characters).
pub fn line_col_of(src: &str, offset: usize) -> (usize, usize) {
    let before = &src.as_bytes()[..offset.min(src.len())];
    let line = before.iter().filter(|b| **b == b'\n').count() + 1;
    let line_start = before
        .iter()
        .rposition(|b| *b == b'\n')
        .map_or(0, |p| p + 1);
    let col = String::from_utf8_lossy(&before[line_start..])
        .chars()
        .count()
        + 1;
    (line, col)
}

/// The structure of a RON document with byte spans.
#[derive(Debug)]
pub struct SourceMap {
    root: Node,
    line_starts: Vec<usize>,
    text: Vec<u8>,
}

impl SourceMap {
    /// Parses the structure of `src`; `None` if it is not well-formed enough to follow.
    pub fn parse(src: &str) -> Option<Self> {
        let mut p = Parser {
            s: src.as_bytes(),
            i: 0,
        };
        p.skip_ws();
        let root = p.value()?;
        let mut line_starts = vec![0];
        line_starts.extend(
            src.bytes()
                .enumerate()
                .filter(|(_, b)| *b == b'\n')
                .map(|(i, _)| i + 1),
        );
        Some(Self {
            root,
            line_starts,
            text: src.as_bytes().to_vec(),
        })
    }

    /// 1-based line and column of a byte offset.
    pub fn line_col(&self, offset: usize) -> (usize, usize) {
        let line = self.line_starts.partition_point(|&s| s <= offset);
        let col = offset - self.line_starts[line - 1] + 1;
        (line, col)
    }

    fn offset(&self, line: usize, col: usize) -> usize {
        let l = line.clamp(1, self.line_starts.len());
        self.line_starts[l - 1] + col.saturating_sub(1)
    }

    /// Line and column where the value at `path` starts. If the path goes deeper than the
    /// source (a defaulted field), the deepest existing parent is used.
    pub fn locate(&self, path: &FieldPath) -> (usize, usize) {
        self.locate_exact(path)
            .unwrap_or_else(|| self.locate_nearest(path))
    }

    /// Where `path` is, only if the whole path is written in the file.
    pub fn locate_exact(&self, path: &FieldPath) -> Option<(usize, usize)> {
        let mut node = &self.root;
        for seg in &path.0 {
            node = match (&node.kind, seg) {
                (Kind::Struct(fields), Seg::Field(name)) => {
                    fields.iter().find(|(k, _)| k == name).map(|(_, n)| n)?
                }
                (Kind::Seq(items), Seg::Index(i)) => items.get(*i)?,
                (Kind::Map(entries), Seg::Key(k)) => {
                    entries.iter().find(|(key, _)| key == k).map(|(_, n)| n)?
                }
                _ => return None,
            };
        }
        Some(self.line_col(node.start))
    }

    /// Where `path` is, or its deepest parent written in the file.
    fn locate_nearest(&self, path: &FieldPath) -> (usize, usize) {
        let mut node = &self.root;
        for seg in &path.0 {
            let next = match (&node.kind, seg) {
                (Kind::Struct(fields), Seg::Field(name)) => {
                    fields.iter().find(|(k, _)| k == name).map(|(_, n)| n)
                }
                (Kind::Seq(items), Seg::Index(i)) => items.get(*i),
                (Kind::Map(entries), Seg::Key(k)) => {
                    entries.iter().find(|(key, _)| key == k).map(|(_, n)| n)
                }
                // A field of an enum variant written as a tuple, etc.: stay at the parent.
                _ => None,
            };
            match next {
                Some(n) => node = n,
                None => break,
            }
        }
        self.line_col(node.start)
    }

    /// The path of the innermost value that contains `line:col`.
    pub fn path_at(&self, line: usize, col: usize) -> FieldPath {
        // Parsers often report the position just before a value: step over blanks to it.
        let mut offset = self.offset(line, col);
        while self
            .text
            .get(offset)
            .is_some_and(|c| c.is_ascii_whitespace())
        {
            offset += 1;
        }
        let mut path = FieldPath::root();
        let mut node = &self.root;
        loop {
            let inside = |n: &Node| n.start <= offset && offset < n.end;
            let next = match &node.kind {
                Kind::Struct(fields) => fields
                    .iter()
                    .find(|(_, n)| inside(n))
                    .map(|(k, n)| (Seg::Field(k.clone()), n)),
                Kind::Seq(items) => items
                    .iter()
                    .enumerate()
                    .find(|(_, n)| inside(n))
                    .map(|(i, n)| (Seg::Index(i), n)),
                Kind::Map(entries) => entries
                    .iter()
                    .find(|(_, n)| inside(n))
                    .map(|(k, n)| (Seg::Key(k.clone()), n)),
                Kind::Scalar => None,
            };
            match next {
                Some((seg, n)) => {
                    path.0.push(seg);
                    node = n;
                }
                None => return path,
            }
        }
    }
}

struct Parser<'a> {
    s: &'a [u8],
    i: usize,
}

impl Parser<'_> {
    fn peek(&self) -> Option<u8> {
        self.s.get(self.i).copied()
    }

    /// Bytes of the whitespace character at the cursor (0 if none): what RON skips,
    /// `char::is_whitespace`, so also the vertical tab and Unicode spaces, which
    /// `u8::is_ascii_whitespace` leaves out (a scene with one then parsed but could not be
    /// located).
    fn whitespace_len(&self) -> usize {
        let rest = &self.s[self.i.min(self.s.len())..];
        let head = &rest[..rest.len().min(4)];
        let text = match std::str::from_utf8(head) {
            Ok(t) => t,
            Err(e) => std::str::from_utf8(&head[..e.valid_up_to()]).unwrap_or(""),
        };
        text.chars()
            .next()
            .filter(|c| c.is_whitespace())
            .map_or(0, char::len_utf8)
    }

    fn skip_ws(&mut self) {
        loop {
            match self.peek() {
                Some(_) if self.whitespace_len() > 0 => self.i += self.whitespace_len(),
                Some(b'/') if self.s.get(self.i + 1) == Some(&b'/') => {
                    while let Some(c) = self.peek() {
                        if c == b'\n' {
                            break;
                        }
                        self.i += 1;
                    }
                }
                Some(b'/') if self.s.get(self.i + 1) == Some(&b'*') => {
                    // Block comments nest in RON.
                    let mut depth = 0;
                    while self.i < self.s.len() {
                        if self.s[self.i..].starts_with(b"/*") {
                            depth += 1;
                            self.i += 2;
                        } else if self.s[self.i..].starts_with(b"*/") {
                            depth -= 1;
                            self.i += 2;
                            if depth == 0 {
                                break;
                            }
                        } else {
                            self.i += 1;
                        }
                    }
                }
                _ => return,
            }
        }
    }

    /// `r"..."` or `r#"..."#` (any number of hashes).
    fn at_raw_string(&self) -> bool {
        let rest = &self.s[self.i + 1..];
        let hashes = rest.iter().take_while(|c| **c == b'#').count();
        rest.get(hashes) == Some(&b'"')
    }

    fn ident(&mut self) -> Option<String> {
        let start = self.i;
        if self.s[self.i..].starts_with(b"r#") {
            self.i += 2;
        }
        while let Some(c) = self.peek() {
            if c.is_ascii_alphanumeric() || c == b'_' {
                self.i += 1;
            } else {
                break;
            }
        }
        (self.i > start).then(|| String::from_utf8_lossy(&self.s[start..self.i]).into_owned())
    }

    fn string(&mut self) -> Option<String> {
        // At an opening quote (or r"/r#"); returns the unescaped-enough content.
        if self.peek() == Some(b'r') {
            self.i += 1;
            let mut hashes = 0;
            while self.peek() == Some(b'#') {
                hashes += 1;
                self.i += 1;
            }
            if self.peek() != Some(b'"') {
                return None;
            }
            self.i += 1;
            let start = self.i;
            loop {
                if self.i >= self.s.len() {
                    return None;
                }
                if self.s[self.i] == b'"'
                    && self.s[self.i + 1..].iter().take(hashes).all(|c| *c == b'#')
                {
                    let content = String::from_utf8_lossy(&self.s[start..self.i]).into_owned();
                    self.i += 1 + hashes;
                    return Some(content);
                }
                self.i += 1;
            }
        }
        let quote = self.peek()?;
        self.i += 1;
        let start = self.i;
        while let Some(c) = self.peek() {
            if c == b'\\' {
                self.i += 2;
                continue;
            }
            if c == quote {
                let content = String::from_utf8_lossy(&self.s[start..self.i]).into_owned();
                self.i += 1;
                return Some(content);
            }
            self.i += 1;
        }
        None
    }

    fn value(&mut self) -> Option<Node> {
        self.skip_ws();
        let start = self.i;
        match self.peek()? {
            b'(' => self.parens(start),
            b'[' => {
                self.i += 1;
                let mut items = Vec::new();
                loop {
                    self.skip_ws();
                    if self.peek()? == b']' {
                        self.i += 1;
                        break;
                    }
                    items.push(self.value()?);
                    self.skip_ws();
                    match self.peek()? {
                        b',' => self.i += 1,
                        b']' => {}
                        _ => return None,
                    }
                }
                Some(Node {
                    start,
                    end: self.i,
                    kind: Kind::Seq(items),
                })
            }
            b'{' => {
                self.i += 1;
                let mut entries = Vec::new();
                loop {
                    self.skip_ws();
                    if self.peek()? == b'}' {
                        self.i += 1;
                        break;
                    }
                    let key_start = self.i;
                    let key = match self.peek()? {
                        b'"' | b'\'' => self.string()?,
                        _ => {
                            self.value()?;
                            String::from_utf8_lossy(&self.s[key_start..self.i])
                                .trim()
                                .to_string()
                        }
                    };
                    self.skip_ws();
                    if self.peek()? != b':' {
                        return None;
                    }
                    self.i += 1;
                    let v = self.value()?;
                    entries.push((key, v));
                    self.skip_ws();
                    match self.peek()? {
                        b',' => self.i += 1,
                        b'}' => {}
                        _ => return None,
                    }
                }
                Some(Node {
                    start,
                    end: self.i,
                    kind: Kind::Map(entries),
                })
            }
            b'"' | b'\'' => {
                self.string()?;
                Some(Node {
                    start,
                    end: self.i,
                    kind: Kind::Scalar,
                })
            }
            b'r' if self.at_raw_string() => {
                self.string()?;
                Some(Node {
                    start,
                    end: self.i,
                    kind: Kind::Scalar,
                })
            }
            c if c.is_ascii_alphabetic() || c == b'_' => {
                self.ident()?;
                self.skip_ws();
                if self.peek() == Some(b'(') {
                    let mut n = self.parens(self.i)?;
                    n.start = start;
                    Some(n)
                } else {
                    Some(Node {
                        start,
                        end: self.i,
                        kind: Kind::Scalar,
                    })
                }
            }
            c if c.is_ascii_digit() || c == b'-' || c == b'+' || c == b'.' => {
                while let Some(c) = self.peek() {
                    if c.is_ascii_alphanumeric() || matches!(c, b'.' | b'-' | b'+' | b'_') {
                        self.i += 1;
                    } else {
                        break;
                    }
                }
                Some(Node {
                    start,
                    end: self.i,
                    kind: Kind::Scalar,
                })
            }
            _ => None,
        }
    }

    /// `( ... )`: a struct if it starts with `ident :`, else a tuple.
    fn parens(&mut self, start: usize) -> Option<Node> {
        self.i += 1; // (
        self.skip_ws();
        let is_struct = {
            let save = self.i;
            let named = self.ident().is_some() && {
                self.skip_ws();
                self.peek() == Some(b':')
            };
            self.i = save;
            named
        };
        let kind = if is_struct {
            let mut fields = Vec::new();
            loop {
                self.skip_ws();
                if self.peek()? == b')' {
                    self.i += 1;
                    break;
                }
                let name = self.ident()?;
                self.skip_ws();
                if self.peek()? != b':' {
                    return None;
                }
                self.i += 1;
                let v = self.value()?;
                fields.push((name, v));
                self.skip_ws();
                match self.peek()? {
                    b',' => self.i += 1,
                    b')' => {}
                    _ => return None,
                }
            }
            Kind::Struct(fields)
        } else {
            let mut items = Vec::new();
            loop {
                self.skip_ws();
                if self.peek()? == b')' {
                    self.i += 1;
                    break;
                }
                items.push(self.value()?);
                self.skip_ws();
                match self.peek()? {
                    b',' => self.i += 1,
                    b')' => {}
                    _ => return None,
                }
            }
            Kind::Seq(items)
        };
        Some(Node {
            start,
            end: self.i,
            kind,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SRC: &str = r#"// a scene
Scene(
    name: "demo",
    materials: {
        "garnet": Elastic(density: 4120.0, youngs_modulus: 248e9, poisson_ratio: 0.3),
    },
    bodies: [
        Solid(
            name: "ball", /* nested /* comment */ */
            mesh: Sphere(centre: (0.0, 1.0, 0.0), radius: -1.0, element_size: 0.1),
        ),
    ],
)"#;

    #[test]
    fn unclosed_strings_and_comments_are_found_where_they_start() {
        let src = "Scene(\n  name: \"open,\n  x: 1,\n)\n";
        let e = lexical_check(src).unwrap_err();
        assert_eq!(line_col_of(src, e.offset), (2, 9));
        assert!(e.message.contains("closing quote"), "{}", e.message);
        // Later quotes would pair up with the open one: still found where it starts.
        let src = "Scene(\n  name: \"open,\n  file: \"a.mcap\",\n)\n";
        assert_eq!(
            line_col_of(src, lexical_check(src).unwrap_err().offset),
            (2, 9)
        );
        let src = "Scene(name: \"open";
        assert!(
            lexical_check(src)
                .unwrap_err()
                .message
                .contains("never closed")
        );
        let src =
            "// a \"quote\" in a comment is fine\nScene(\n  /* open /* nested */\n  x: 1,\n)\n";
        let e = lexical_check(src).unwrap_err();
        assert_eq!(line_col_of(src, e.offset), (3, 3));
        assert!(e.message.contains("block comment"), "{}", e.message);
        let src = "Scene(name: r#\"a \"quoted\" word\"#, s: \"\\\" escaped\", c: '(', r#type: 1)";
        assert_eq!(lexical_check(src), Ok(()));
        assert!(lexical_check("Scene(name: r##\"never\"#)").is_err());
    }

    /// RON skips every Unicode space (the vertical tab among them): so must the locator,
    /// or a scene that parses has errors it cannot place (found by tests/fuzz.rs).
    #[test]
    fn a_vertical_tab_or_a_unicode_space_is_whitespace_here_too() {
        for space in ["\u{b}", "\u{a0}", "\u{2028}"] {
            let src = SRC.replace("name: \"ball\",", &format!("name: \"ball\",{space}"));
            let map = SourceMap::parse(&src).expect("parses");
            let path = FieldPath::root().field("bodies").index(0).field("mesh");
            assert_eq!(map.locate_exact(&path).map(|(l, _)| l), Some(10));
        }
    }

    #[test]
    fn deep_nesting_is_refused_at_the_first_bracket_too_deep() {
        let ok = format!("{}{}", "[".repeat(MAX_NESTING), "]".repeat(MAX_NESTING));
        assert_eq!(lexical_check(&ok), Ok(()));
        let deep = format!("x: {}{}", "(".repeat(50_000), ")".repeat(50_000));
        let e = lexical_check(&deep).unwrap_err();
        assert_eq!(e.offset, 3 + MAX_NESTING);
    }

    #[test]
    fn locates_fields_and_indices() {
        let map = SourceMap::parse(SRC).unwrap();
        let p = FieldPath::root()
            .field("bodies")
            .index(0)
            .field("mesh")
            .field("radius");
        assert_eq!(map.locate(&p), (10, 59));
        let p = FieldPath::root()
            .field("materials")
            .key("garnet")
            .field("poisson_ratio");
        assert_eq!(map.locate(&p), (5, 82));
        // Missing (defaulted) fields fall back to their parent.
        let p = FieldPath::root().field("bodies").index(0).field("velocity");
        assert_eq!(map.locate(&p), (8, 9));
    }

    #[test]
    fn finds_the_path_at_a_position() {
        let map = SourceMap::parse(SRC).unwrap();
        let p = map.path_at(10, 61);
        assert_eq!(p.to_string(), "bodies[0].mesh.radius");
        let p = map.path_at(5, 37);
        assert_eq!(p.to_string(), "materials[\"garnet\"].density");
        // A position on the blank before a value belongs to that value.
        assert_eq!(map.path_at(10, 58).to_string(), "bodies[0].mesh.radius");
    }
}
