//! OBJ lines → statements, by the line rules OBJ and MTL share (`assets::lines`): numbers
//! parsed, names checked to be UTF-8, every error a message with the byte it points at. It keeps
//! no state between lines: what an index refers to, and which part a face belongs to, are
//! decided by the reader and the naming policy. Nothing is allocated per line but names.

use glam::Vec3;

use crate::assets::lines::{
    LineError, Name, component, floats, floats_then_tokens, name, numbers, split_keyword, tokens,
};

/// One line of an OBJ file that matters to the triangles drawn.
#[derive(Clone, Debug, PartialEq)]
pub(super) enum Statement<'a> {
    /// A position, with the colour written after it (`v x y z r g b`, as MeshLab and scanners
    /// write; `v x y z w r g b` too), in 0..=1.
    Position(Vec3, Option<[f32; 3]>),
    TexCoord([f32; 2]),
    /// Bad normals are repaired when a face uses them, so NaN is allowed here.
    Normal(Vec3),
    /// The corners as written; [`corners`] reads them.
    Face(&'a [u8]),
    /// `l`: a polyline's corners as written (`v` or `v/vt`).
    Line(&'a [u8]),
    /// `p`: points as written.
    Points(&'a [u8]),
    /// `g NAME` ("default" when no name is given).
    Group(Name<'a>),
    /// `o NAME`.
    Object(Name<'a>),
    /// `usemtl NAME`; an empty name where none is given.
    UseMtl(Name<'a>),
    /// File names as written; `\ ` escapes a space inside a name.
    MtlLib(Vec<String>),
    /// The original program's `material PRESET`.
    Preset(Name<'a>),
    /// `s N`: the smoothing group of the faces after it; `s off` and `s 0` are none (0).
    /// `None` for a group that is not a number.
    Smoothing(Option<u32>),
    /// Any other statement, by its keyword: free-form geometry, extensions, or words that are
    /// not OBJ at all.
    Other(&'a [u8]),
}

/// The colour after a position, where one is written: three numbers after x y z, or after
/// x y z w. Written 0..=1, or 0..=255 where a channel is above 1 (as some scanners write).
/// `after_xyz` are the line's tokens after its position.
fn vertex_color<'a>(after_xyz: impl Iterator<Item = &'a [u8]>) -> Result<Option<[f32; 3]>, String> {
    // `r g b` or `w r g b`; five tokens or more are not a colour.
    let mut tail: [&[u8]; 4] = [b""; 4];
    let mut count = 0;
    for token in after_xyz.take(5) {
        if let Some(slot) = tail.get_mut(count) {
            *slot = token;
        }
        count += 1;
    }
    if count != 3 && count != 4 {
        return Ok(None);
    }
    let mut color = [0.0; 3];
    for (channel, token) in color.iter_mut().zip(&tail[count - 3..count]) {
        *channel = component(token, "vertex colour")?;
        if !channel.is_finite() || *channel < 0.0 {
            return Err(format!(
                "vertex colour component {} must be a number from 0 to 1 (or 255)",
                String::from_utf8_lossy(token)
            ));
        }
    }
    if color.iter().any(|&c| c > 1.0) {
        color = color.map(|c| (c / 255.0).min(1.0));
    }
    Ok(Some(color))
}

/// One corner of a face as written: 1-based indices, or negative ones counting back.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct RawCorner<'a> {
    /// The corner as written (`3/1/2`), for messages.
    pub token: &'a [u8],
    pub position: i64,
    pub uv: Option<i64>,
    pub normal: Option<i64>,
}

/// Reads one trimmed, non-empty, non-comment line.
pub(super) fn statement(line: &[u8]) -> Result<Statement<'_>, LineError> {
    let (keyword, rest) = split_keyword(line);
    Ok(match keyword {
        b"v" => {
            let ([x, y, z], after_xyz) = floats_then_tokens::<3>(rest, "vertex")?;
            Statement::Position(Vec3::new(x, y, z), vertex_color(after_xyz)?)
        }
        b"vt" => {
            // `vt u` alone means v = 0; given a second value, it must be a number too.
            let uv = if tokens(rest).nth(1).is_some() {
                floats::<2>(rest, "texture coordinate")?
            } else {
                let [u] = floats::<1>(rest, "texture coordinate")?;
                [u, 0.0]
            };
            Statement::TexCoord(uv)
        }
        b"vn" => {
            let [x, y, z] = numbers::<3>(rest, "normal")?;
            Statement::Normal(Vec3::new(x, y, z))
        }
        b"f" => Statement::Face(rest),
        b"l" => Statement::Line(rest),
        b"p" => Statement::Points(rest),
        b"g" if rest.is_empty() => Statement::Group(Name::plain("default")),
        b"g" => Statement::Group(name(line, rest)),
        b"o" => Statement::Object(name(line, rest)),
        b"usemtl" => Statement::UseMtl(name(line, rest)),
        b"mtllib" => {
            // A file name that is not UTF-8 is not the file: refused, not guessed at.
            let files = std::str::from_utf8(rest)
                .map(split_escaped)
                .map_err(|e| LineError {
                    message: format!(
                        "the file name is not UTF-8 text (byte 0x{:02X})",
                        rest[e.valid_up_to()]
                    ),
                    byte: Some(
                        rest.as_ptr() as usize - line.as_ptr() as usize + e.valid_up_to() + 1,
                    ),
                })?;
            if files.is_empty() {
                return Err("mtllib needs a file name".into());
            }
            Statement::MtlLib(files)
        }
        b"material" if rest.is_empty() => return Err("material needs a preset name".into()),
        b"material" => Statement::Preset(name(line, rest)),
        b"s" => Statement::Smoothing(match rest {
            b"off" => Some(0),
            group => std::str::from_utf8(group).ok().and_then(|g| g.parse().ok()),
        }),
        _ => Statement::Other(keyword),
    })
}

/// The OBJ elements phong draws.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Element {
    Face,
    Line,
    Points,
}

impl Element {
    /// What errors and warnings call one.
    pub fn noun(self) -> &'static str {
        match self {
            Element::Face => "face",
            Element::Line => "line",
            Element::Points => "point element",
        }
    }

    pub fn fewest_corners(self) -> usize {
        match self {
            Element::Face => 3,
            Element::Line => 2,
            Element::Points => 1,
        }
    }
}

/// OBJ statements phong reads past: they draw no triangles, but they mark a file as OBJ.
const OTHER_OBJ_STATEMENTS: &[&[u8]] = &[
    b"vp",
    b"cstype",
    b"deg",
    b"bmat",
    b"step",
    b"curv",
    b"curv2",
    b"surf",
    b"parm",
    b"trim",
    b"hole",
    b"scrv",
    b"sp",
    b"end",
    b"con",
    b"mg",
    b"bevel",
    b"c_interp",
    b"d_interp",
    b"lod",
    b"usemap",
    b"maplib",
    b"shadow_obj",
    b"trace_obj",
    b"ctech",
    b"stech",
];

/// Whether `keyword` is an OBJ statement phong reads past: it draws nothing, but marks a file
/// as OBJ.
pub(super) fn is_read_past(keyword: &[u8]) -> bool {
    OTHER_OBJ_STATEMENTS.contains(&keyword)
}

/// The corners of an `element`'s `rest`, which errors name.
pub(super) fn corners(
    rest: &[u8],
    element: Element,
) -> impl Iterator<Item = Result<RawCorner<'_>, String>> {
    tokens(rest).map(move |token| raw_corner(token, element.noun()))
}

fn raw_corner<'a>(token: &'a [u8], element: &str) -> Result<RawCorner<'a>, String> {
    let mut fields = token.split(|&b| b == b'/');
    let index = |field: &[u8], what: &str| -> Result<i64, String> {
        parse_index(field).ok_or_else(|| {
            let digits = field.strip_prefix(b"-").unwrap_or(field);
            let kind = if !digits.is_empty() && digits.iter().all(u8::is_ascii_digit) {
                "is too large"
            } else {
                "is not an integer"
            };
            format!(
                "{element} vertex '{}': {what} index '{}' {kind}",
                String::from_utf8_lossy(token),
                String::from_utf8_lossy(field)
            )
        })
    };
    let position = index(fields.next().unwrap_or(b""), "vertex")?;
    let uv = match fields.next() {
        Some(field) if !field.is_empty() => Some(index(field, "texture coordinate")?),
        _ => None,
    };
    let normal = match fields.next() {
        Some(field) if !field.is_empty() => Some(index(field, "normal")?),
        _ => None,
    };
    if fields.next().is_some() {
        return Err(format!(
            "{element} vertex '{}' has more than 3 indices",
            String::from_utf8_lossy(token)
        ));
    }
    Ok(RawCorner {
        token,
        position,
        uv,
        normal,
    })
}

/// An optionally signed decimal integer of at most 18 digits (no overflow possible).
fn parse_index(field: &[u8]) -> Option<i64> {
    let (negative, digits) = match field.split_first() {
        Some((b'-', rest)) => (true, rest),
        Some((b'+', rest)) => (false, rest),
        _ => (false, field),
    };
    if digits.is_empty() || digits.len() > 18 {
        return None;
    }
    let mut value: i64 = 0;
    for &digit in digits {
        if !digit.is_ascii_digit() {
            return None;
        }
        value = value * 10 + i64::from(digit - b'0');
    }
    Some(if negative { -value } else { value })
}

/// File names in an `mtllib` line, where `\ ` escapes a space inside a name.
fn split_escaped(rest: &str) -> Vec<String> {
    let mut names = Vec::new();
    let mut current = String::new();
    let mut chars = rest.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '\\' if chars.peek() == Some(&' ') => {
                current.push(' ');
                chars.next();
            }
            c if c.is_whitespace() => {
                if !current.is_empty() {
                    names.push(std::mem::take(&mut current));
                }
            }
            c => current.push(c),
        }
    }
    if !current.is_empty() {
        names.push(current);
    }
    names
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn statements_read_their_numbers_and_names() {
        assert_eq!(
            statement(b"v 1 2 3 0.5").unwrap(),
            Statement::Position(Vec3::new(1.0, 2.0, 3.0), None)
        );
        let color = |line: &[u8]| match statement(line) {
            Ok(Statement::Position(_, color)) => Ok(color),
            other => Err(format!("{other:?}")),
        };
        assert_eq!(color(b"v 1 2 3 0.5 0.25 1"), Ok(Some([0.5, 0.25, 1.0])));
        assert_eq!(color(b"v 1 2 3 1 0.5 0.25 1"), Ok(Some([0.5, 0.25, 1.0])));
        assert_eq!(color(b"v 0 0 0 255 51 0"), Ok(Some([1.0, 0.2, 0.0])));
        assert_eq!(
            color(b"v 0 0 0 1 0.5"),
            Ok(None),
            "five numbers say no colour"
        );
        for bad in [
            &b"v 0 0 0 0.5 x 1"[..],
            b"v 0 0 0 0.5 -1 1",
            b"v 0 0 0 nan 0 0",
        ] {
            assert!(color(bad).is_err(), "{:?}", String::from_utf8_lossy(bad));
        }
        assert_eq!(
            statement(b"vt 0.25").unwrap(),
            Statement::TexCoord([0.25, 0.0])
        );
        for bad_v in [&b"vt 0.25 x"[..], b"vt 0.25 inf"] {
            assert!(
                statement(bad_v).is_err(),
                "{:?}",
                String::from_utf8_lossy(bad_v)
            );
        }
        assert_eq!(
            statement(b"g  left wall").unwrap(),
            Statement::Group(Name::plain("left wall"))
        );
        assert_eq!(
            statement(b"g").unwrap(),
            Statement::Group(Name::plain("default"))
        );
        assert_eq!(
            statement(b"usemtl Material #25").unwrap(),
            Statement::UseMtl(Name::plain("Material #25"))
        );
        assert_eq!(statement(b"s off").unwrap(), Statement::Smoothing(Some(0)));
        assert_eq!(statement(b"s 3").unwrap(), Statement::Smoothing(Some(3)));
        assert_eq!(statement(b"s on").unwrap(), Statement::Smoothing(None));
        let Statement::Face(rest) = statement(b"f 1/2/3 -1//2 4 # a quad").unwrap() else {
            panic!("a face");
        };
        let read: Vec<_> = corners(rest, Element::Face).map(Result::unwrap).collect();
        assert_eq!(
            read,
            [
                RawCorner {
                    token: b"1/2/3",
                    position: 1,
                    uv: Some(2),
                    normal: Some(3)
                },
                RawCorner {
                    token: b"-1//2",
                    position: -1,
                    uv: None,
                    normal: Some(2)
                },
                RawCorner {
                    token: b"4",
                    position: 4,
                    uv: None,
                    normal: None
                },
            ]
        );
    }

    #[test]
    fn indices_are_plain_integers() {
        assert_eq!(parse_index(b"-12"), Some(-12));
        assert_eq!(parse_index(b"+3"), Some(3));
        for bad in [&b""[..], b"-", b"1.5", b"1e3", b"9999999999999999999", b"x"] {
            assert_eq!(parse_index(bad), None, "{bad:?}");
        }
    }
}
