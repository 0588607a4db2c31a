//! A small reader of WKT (OGC 01-009 "WKT1", ESRI's dialect, and ISO 19162 "WKT2") into a
//! tree of keyword nodes, enough to find a coordinate system's kind, units and EPSG code.

/// One `KEYWORD[arg, arg, …]` node; keywords are upper-cased.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Node {
    /// The keyword, upper case (`PROJCS`, `UNIT`, …).
    pub name: String,
    /// The arguments in order.
    pub args: Vec<Arg>,
}

/// An argument of a [`Node`].
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Arg {
    /// A quoted string, or a bare word such as `EAST`.
    Text(String),
    /// A number.
    Num(f64),
    /// A nested node.
    Node(Node),
}

impl Node {
    /// The child nodes named any of `names`, in order.
    pub fn children<'a>(&'a self, names: &'a [&str]) -> impl Iterator<Item = &'a Node> + 'a {
        self.args.iter().filter_map(move |a| match a {
            Arg::Node(n) if names.contains(&n.name.as_str()) => Some(n),
            _ => None,
        })
    }

    /// The first child node named any of `names`.
    pub fn child(&self, names: &[&str]) -> Option<&Node> {
        self.args.iter().find_map(|a| match a {
            Arg::Node(n) if names.contains(&n.name.as_str()) => Some(n),
            _ => None,
        })
    }

    /// The `i`-th argument as text (quoted string or bare word).
    pub fn text(&self, i: usize) -> Option<&str> {
        match self.args.get(i)? {
            Arg::Text(s) => Some(s),
            _ => None,
        }
    }

    /// The `i`-th argument as a number (a quoted number counts, as in `AUTHORITY["EPSG","4326"]`).
    pub fn num(&self, i: usize) -> Option<f64> {
        match self.args.get(i)? {
            Arg::Num(v) => Some(*v),
            Arg::Text(s) => s.trim().parse().ok(),
            Arg::Node(_) => None,
        }
    }

    /// Whether this node or any node below it is named any of `names`.
    pub fn contains(&self, names: &[&str]) -> bool {
        self.args.iter().any(|a| match a {
            Arg::Node(n) => names.contains(&n.name.as_str()) || n.contains(names),
            _ => false,
        })
    }

    /// Every text argument of this node and the nodes below it, upper case, joined.
    pub fn all_text(&self) -> String {
        let mut s = String::new();
        for a in &self.args {
            match a {
                Arg::Text(t) => {
                    s.push_str(&t.to_ascii_uppercase());
                    s.push(' ');
                }
                Arg::Node(n) => s.push_str(&n.all_text()),
                Arg::Num(_) => {}
            }
        }
        s
    }
}

/// Parses WKT text into its outermost node; `None` if it is not WKT (or is malformed).
pub(crate) fn parse(text: &str) -> Option<Node> {
    let mut p = Parser {
        s: text.trim_start_matches('\u{feff}').trim().as_bytes(),
        i: 0,
        depth: 0,
    };
    let node = p.node()?;
    p.skip_ws();
    (p.i == p.s.len()).then_some(node)
}

struct Parser<'a> {
    s: &'a [u8],
    i: usize,
    depth: usize,
}

impl Parser<'_> {
    fn skip_ws(&mut self) {
        while self.s.get(self.i).is_some_and(u8::is_ascii_whitespace) {
            self.i += 1;
        }
    }

    fn word(&mut self) -> Option<String> {
        self.skip_ws();
        let start = self.i;
        while self
            .s
            .get(self.i)
            .is_some_and(|c| c.is_ascii_alphanumeric() || *c == b'_')
        {
            self.i += 1;
        }
        (self.i > start).then(|| String::from_utf8_lossy(&self.s[start..self.i]).into_owned())
    }

    fn node(&mut self) -> Option<Node> {
        // Deep nesting is malformed for a coordinate system; it also bounds the recursion.
        if self.depth > 32 {
            return None;
        }
        let name = self.word()?.to_ascii_uppercase();
        self.skip_ws();
        let close = match self.s.get(self.i)? {
            b'[' => b']',
            b'(' => b')',
            _ => return None,
        };
        self.i += 1;
        self.depth += 1;
        let mut args = Vec::new();
        loop {
            self.skip_ws();
            match *self.s.get(self.i)? {
                c if c == close && args.is_empty() => {
                    self.i += 1;
                    break;
                }
                b'"' => args.push(Arg::Text(self.quoted()?)),
                c if c == b'-' || c == b'+' || c == b'.' || c.is_ascii_digit() => {
                    args.push(Arg::Num(self.number()?))
                }
                _ => {
                    let save = self.i;
                    let w = self.word()?;
                    self.skip_ws();
                    if matches!(self.s.get(self.i), Some(b'[' | b'(')) {
                        self.i = save;
                        args.push(Arg::Node(self.node()?));
                    } else {
                        args.push(Arg::Text(w));
                    }
                }
            }
            self.skip_ws();
            match *self.s.get(self.i)? {
                b',' => self.i += 1,
                c if c == close => {
                    self.i += 1;
                    break;
                }
                _ => return None,
            }
        }
        self.depth -= 1;
        Some(Node { name, args })
    }

    fn quoted(&mut self) -> Option<String> {
        self.i += 1;
        let mut out = Vec::new();
        loop {
            let c = *self.s.get(self.i)?;
            self.i += 1;
            if c == b'"' {
                if self.s.get(self.i) == Some(&b'"') {
                    out.push(b'"');
                    self.i += 1;
                } else {
                    return Some(String::from_utf8_lossy(&out).into_owned());
                }
            } else {
                out.push(c);
            }
        }
    }

    fn number(&mut self) -> Option<f64> {
        let start = self.i;
        while self
            .s
            .get(self.i)
            .is_some_and(|c| c.is_ascii_digit() || b"+-.eE".contains(c))
        {
            self.i += 1;
        }
        std::str::from_utf8(&self.s[start..self.i])
            .ok()?
            .parse()
            .ok()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_nested_nodes_quotes_and_bare_words() {
        let n = parse(
            r#"PROJCS["a ""b""",GEOGCS["WGS 84"],UNIT["US survey foot",0.3048006096012192],
               AXIS["Easting",EAST],AUTHORITY["EPSG","2227"]]"#,
        )
        .unwrap();
        assert_eq!(n.name, "PROJCS");
        assert_eq!(n.text(0), Some("a \"b\""));
        let unit = n.child(&["UNIT"]).unwrap();
        assert_eq!(unit.num(1), Some(0.304_800_609_601_219_2));
        assert_eq!(n.child(&["AXIS"]).unwrap().text(1), Some("EAST"));
        assert_eq!(n.child(&["AUTHORITY"]).unwrap().num(1), Some(2227.0));
        assert!(n.contains(&["GEOGCS"]) && !n.contains(&["VERT_CS"]));
        assert_eq!(parse("PROJCS[\"x\""), None);
        assert_eq!(parse("Projection UTM"), None);
        assert_eq!(parse("CS(\"x\") trailing"), None);
    }
}
