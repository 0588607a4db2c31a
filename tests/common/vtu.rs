//! A reader of the VTU files runup writes, for the tests (no VTK library): a strict parser of
//! the XML subset they use (prolog, elements, attributes, the five entities and character
//! references, text; panics on anything else, so a file that is not well-formed fails the
//! test) and a decoder of base64 inline arrays with a UInt64 byte-count header.

use std::path::Path;

/// An XML element: name, attributes in order, children, and its text (unescaped, joined).
#[derive(Debug)]
pub struct Element {
    pub name: String,
    pub attrs: Vec<(String, String)>,
    pub children: Vec<Element>,
    pub text: String,
}

impl Element {
    /// The attribute `key`.
    pub fn attr(&self, key: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }

    /// The only child named `name`; panics if there is none or several.
    pub fn child(&self, name: &str) -> &Element {
        let mut it = self.children.iter().filter(|c| c.name == name);
        let c = it
            .next()
            .unwrap_or_else(|| panic!("<{}> has no <{name}>", self.name));
        assert!(it.next().is_none(), "<{}> has several <{name}>", self.name);
        c
    }
}

/// Parses a whole XML document (an optional `<?xml ...?>` prolog, one root element, nothing
/// after it but whitespace).
pub fn parse_xml(doc: &str) -> Element {
    let mut p = Parser { s: doc, i: 0 };
    if p.rest().starts_with("<?xml") {
        let end = p.rest().find("?>").expect("unterminated <?xml prolog");
        p.i += end + 2;
    }
    p.skip_ws();
    let root = p.element();
    p.skip_ws();
    assert_eq!(p.i, doc.len(), "content after the root element");
    root
}

struct Parser<'a> {
    s: &'a str,
    i: usize,
}

impl<'a> Parser<'a> {
    fn rest(&self) -> &'a str {
        &self.s[self.i..]
    }

    fn skip_ws(&mut self) {
        let r = self.rest();
        self.i += r.len() - r.trim_start_matches([' ', '\t', '\n', '\r']).len();
    }

    fn name(&mut self) -> String {
        let r = self.rest();
        let n = r
            .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_' || c == '-' || c == ':'))
            .unwrap_or(r.len());
        assert!(n > 0, "expected a name at byte {}", self.i);
        self.i += n;
        r[..n].to_string()
    }

    fn expect(&mut self, lit: &str) {
        assert!(
            self.rest().starts_with(lit),
            "expected {lit:?} at byte {}: {:?}",
            self.i,
            &self.rest()[..self.rest().len().min(40)]
        );
        self.i += lit.len();
    }

    fn element(&mut self) -> Element {
        self.expect("<");
        let name = self.name();
        let mut attrs: Vec<(String, String)> = Vec::new();
        loop {
            self.skip_ws();
            if self.rest().starts_with("/>") {
                self.i += 2;
                return Element {
                    name,
                    attrs,
                    children: Vec::new(),
                    text: String::new(),
                };
            }
            if self.rest().starts_with('>') {
                self.i += 1;
                break;
            }
            let key = self.name();
            self.skip_ws();
            self.expect("=");
            self.skip_ws();
            let quote = &self.rest()[..1];
            assert!(quote == "\"" || quote == "'", "unquoted value of {key}");
            let quote = quote.to_string();
            self.i += 1;
            let end = self.rest().find(&quote).expect("unterminated attribute");
            let raw = &self.rest()[..end];
            assert!(!raw.contains('<'), "'<' in attribute {key}");
            let value = unescape(raw);
            self.i += end + 1;
            assert!(
                attrs.iter().all(|(k, _)| *k != key),
                "attribute {key} twice"
            );
            attrs.push((key, value));
        }
        let mut children = Vec::new();
        let mut text = String::new();
        loop {
            let r = self.rest();
            let lt = r.find('<').expect("unterminated element");
            text.push_str(&unescape(&r[..lt]));
            self.i += lt;
            if self.rest().starts_with("</") {
                self.i += 2;
                let close = self.name();
                assert_eq!(close, name, "</{close}> closes <{name}>");
                self.skip_ws();
                self.expect(">");
                return Element {
                    name,
                    attrs,
                    children,
                    text,
                };
            }
            children.push(self.element());
        }
    }
}

/// Text with its entity and character references replaced; panics on a bare `&`, `>` is allowed.
fn unescape(s: &str) -> String {
    let mut out = String::new();
    let mut rest = s;
    while let Some(amp) = rest.find('&') {
        out.push_str(&rest[..amp]);
        let semi = rest[amp..].find(';').expect("'&' without ';'") + amp;
        let ent = &rest[amp + 1..semi];
        let c = match ent {
            "amp" => '&',
            "lt" => '<',
            "gt" => '>',
            "quot" => '"',
            "apos" => '\'',
            _ => {
                let code = if let Some(h) = ent.strip_prefix("#x") {
                    u32::from_str_radix(h, 16)
                } else if let Some(d) = ent.strip_prefix('#') {
                    d.parse()
                } else {
                    panic!("unknown entity &{ent};")
                };
                char::from_u32(code.expect("a number")).expect("a character")
            }
        };
        out.push(c);
        rest = &rest[semi + 1..];
    }
    out.push_str(rest);
    out
}

/// Decodes standard, padded base64; panics on anything else.
pub fn base64_decode(s: &str) -> Vec<u8> {
    let b = s.as_bytes();
    assert!(b.len().is_multiple_of(4), "base64 of {} chars", b.len());
    let val = |c: u8| -> u32 {
        match c {
            b'A'..=b'Z' => u32::from(c - b'A'),
            b'a'..=b'z' => u32::from(c - b'a') + 26,
            b'0'..=b'9' => u32::from(c - b'0') + 52,
            b'+' => 62,
            b'/' => 63,
            _ => panic!("not base64: {:?}", c as char),
        }
    };
    let mut out = Vec::with_capacity(b.len() / 4 * 3);
    for (k, q) in b.chunks(4).enumerate() {
        let pad = q.iter().rev().take_while(|&&c| c == b'=').count();
        assert!(
            pad <= 2 && (pad == 0 || k + 1 == b.len() / 4),
            "bad padding"
        );
        let v = q[..4 - pad].iter().fold(0u32, |v, &c| (v << 6) | val(c)) << (6 * pad);
        out.extend_from_slice(&v.to_be_bytes()[1..4 - pad]);
    }
    out
}

/// One `DataArray`: where it is (`PointData`, `Points` or `Cells`), its name (empty for the
/// points), VTK type, components, and its values' bytes (the header checked and removed).
#[derive(Debug)]
pub struct Array {
    pub section: String,
    pub name: String,
    pub ty: String,
    pub components: usize,
    pub bytes: Vec<u8>,
}

impl Array {
    /// The values as f32 (the type must be Float32).
    pub fn f32s(&self) -> Vec<f32> {
        assert_eq!(self.ty, "Float32", "{}", self.name);
        self.bytes
            .chunks_exact(4)
            .map(|b| f32::from_le_bytes(b.try_into().unwrap()))
            .collect()
    }

    /// The values as u64 (the type must be UInt64).
    pub fn u64s(&self) -> Vec<u64> {
        assert_eq!(self.ty, "UInt64", "{}", self.name);
        self.bytes
            .chunks_exact(8)
            .map(|b| u64::from_le_bytes(b.try_into().unwrap()))
            .collect()
    }
}

/// A VTU file as runup writes it: point and cell counts, the active scalars' name, the arrays
/// in file order.
#[derive(Debug)]
pub struct Vtu {
    pub points: usize,
    pub cells: usize,
    pub scalars: Option<String>,
    pub arrays: Vec<Array>,
}

impl Vtu {
    /// The array `name` of `section`.
    pub fn array(&self, section: &str, name: &str) -> &Array {
        self.arrays
            .iter()
            .find(|a| a.section == section && a.name == name)
            .unwrap_or_else(|| panic!("no {section} array {name:?}"))
    }

    /// The point data arrays' `(name, type)` in file order.
    pub fn point_data(&self) -> Vec<(&str, &str)> {
        self.arrays
            .iter()
            .filter(|a| a.section == "PointData")
            .map(|a| (a.name.as_str(), a.ty.as_str()))
            .collect()
    }
}

/// Reads and checks the VTU at `path`: the header runup writes, one piece, and every array
/// base64 inline with a byte count that matches its length and the piece's counts.
pub fn read_vtu(path: &Path) -> Vtu {
    let text = std::fs::read_to_string(path).unwrap();
    let root = parse_xml(&text);
    assert_eq!(root.name, "VTKFile");
    for (k, v) in [
        ("type", "UnstructuredGrid"),
        ("byte_order", "LittleEndian"),
        ("header_type", "UInt64"),
    ] {
        assert_eq!(root.attr(k), Some(v), "{k} of {}", path.display());
    }
    let piece = root.child("UnstructuredGrid").child("Piece");
    let count = |k: &str| -> usize { piece.attr(k).expect(k).parse().unwrap() };
    let (points, cells) = (count("NumberOfPoints"), count("NumberOfCells"));
    let mut arrays = Vec::new();
    for section in ["PointData", "Points", "Cells"] {
        for a in &piece.child(section).children {
            assert_eq!(a.name, "DataArray");
            assert_eq!(a.attr("format"), Some("binary"));
            let ty = a.attr("type").expect("type").to_string();
            let size = match ty.as_str() {
                "UInt8" => 1,
                "UInt32" | "Float32" => 4,
                "UInt64" => 8,
                t => panic!("type {t}"),
            };
            let components: usize = a.attr("NumberOfComponents").unwrap_or("1").parse().unwrap();
            let raw = base64_decode(&a.text);
            let len = u64::from_le_bytes(raw[..8].try_into().unwrap()) as usize;
            let bytes = raw[8..].to_vec();
            assert_eq!(len, bytes.len(), "header of {:?}", a.attr("Name"));
            let n = if section == "Cells" { cells } else { points };
            assert_eq!(bytes.len(), n * components * size, "{:?}", a.attr("Name"));
            arrays.push(Array {
                section: section.to_string(),
                name: a.attr("Name").unwrap_or("").to_string(),
                ty,
                components,
                bytes,
            });
        }
    }
    Vtu {
        points,
        cells,
        scalars: piece.child("PointData").attr("Scalars").map(str::to_string),
        arrays,
    }
}
