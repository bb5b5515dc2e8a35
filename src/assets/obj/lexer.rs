//! OBJ text → statements: one per line, comments and blank lines skipped, numbers parsed, and
//! every error a message for the caller to give its line. It keeps no state between lines: what
//! an index refers to, and which part a face belongs to, are decided by the reader and the
//! naming policy.

use glam::Vec3;

/// One line of an OBJ file that matters to the triangles drawn.
#[derive(Clone, Debug, PartialEq)]
pub(super) enum Statement<'a> {
    Position(Vec3),
    TexCoord([f32; 2]),
    /// Bad normals are repaired when a face uses them, so NaN is allowed here.
    Normal(Vec3),
    Face(Vec<RawCorner<'a>>),
    /// `g NAME`; several names are joined by one space, none is "default".
    Group(String),
    /// `o NAME`.
    Object(String),
    UseMtl(&'a str),
    /// File names as written; `\ ` escapes a space inside a name.
    MtlLib(Vec<String>),
    /// The original program's `material PRESET`.
    Preset(&'a str),
}

/// One corner of a face as written: 1-based indices, or negative ones counting back.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct RawCorner<'a> {
    /// The corner as written (`3/1/2`), for messages.
    pub token: &'a str,
    pub position: &'a str,
    pub uv: Option<&'a str>,
    pub normal: Option<&'a str>,
}

/// The lines of `text` with their 1-based numbers, comments cut and whitespace trimmed, empty
/// ones left out.
pub(super) fn lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    text.lines().enumerate().filter_map(|(index, raw)| {
        let content = raw.split('#').next().unwrap_or("").trim();
        (!content.is_empty()).then_some((index + 1, content))
    })
}

/// Reads one trimmed, non-empty line; `None` for statements that do not affect the triangles
/// (smoothing groups, lines, points, free-form geometry, vendor extensions).
pub(super) fn statement(content: &str) -> Result<Option<Statement<'_>>, String> {
    let (keyword, rest) = match content.split_once(char::is_whitespace) {
        Some((keyword, rest)) => (keyword, rest.trim()),
        None => (content, ""),
    };
    Ok(Some(match keyword {
        "v" => {
            let [x, y, z] = parse_floats::<3>(rest, "vertex")?;
            Statement::Position(Vec3::new(x, y, z))
        }
        "vt" => {
            let uv = parse_floats::<2>(rest, "texture coordinate")
                .or_else(|_| parse_floats::<1>(rest, "texture coordinate").map(|[u]| [u, 0.0]))?;
            Statement::TexCoord(uv)
        }
        "vn" => {
            let [x, y, z] = parse_numbers::<3>(rest, "normal")?;
            Statement::Normal(Vec3::new(x, y, z))
        }
        "f" => Statement::Face(
            rest.split_whitespace()
                .map(raw_corner)
                .collect::<Result<_, _>>()?,
        ),
        "g" => Statement::Group(group_name(rest)),
        "o" => Statement::Object(group_name(rest)),
        "usemtl" if rest.is_empty() => return Err("usemtl needs a material name".into()),
        "usemtl" => Statement::UseMtl(rest),
        "mtllib" => {
            let files = split_escaped(rest);
            if files.is_empty() {
                return Err("mtllib needs a file name".into());
            }
            Statement::MtlLib(files)
        }
        "material" if rest.is_empty() => return Err("material needs a preset name".into()),
        "material" => Statement::Preset(rest),
        _ => return Ok(None),
    }))
}

fn raw_corner(token: &str) -> Result<RawCorner<'_>, String> {
    let mut fields = token.split('/');
    let position = fields.next().unwrap_or("");
    let uv = fields.next().filter(|s| !s.is_empty());
    let normal = fields.next().filter(|s| !s.is_empty());
    if fields.next().is_some() {
        return Err(format!("face vertex '{token}' has more than 3 indices"));
    }
    Ok(RawCorner {
        token,
        position,
        uv,
        normal,
    })
}

fn group_name(rest: &str) -> String {
    if rest.is_empty() {
        "default".into()
    } else {
        rest.split_whitespace().collect::<Vec<_>>().join(" ")
    }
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

/// Parses the first N numbers of a statement, which may carry more (`v x y z w`, vertex colours).
fn parse_numbers<const N: usize>(rest: &str, what: &str) -> Result<[f32; N], String> {
    let mut values = [0.0; N];
    let mut tokens = rest.split_whitespace();
    for (i, value) in values.iter_mut().enumerate() {
        let token = tokens
            .next()
            .ok_or_else(|| format!("{what} needs {N} numbers, found {i}"))?;
        *value = token
            .parse()
            .map_err(|_| format!("{what} component '{token}' is not a number"))?;
    }
    Ok(values)
}

/// Like [`parse_numbers`], and refuses NaN and infinity.
fn parse_floats<const N: usize>(rest: &str, what: &str) -> Result<[f32; N], String> {
    let values = parse_numbers::<N>(rest, what)?;
    match values.iter().find(|v| !v.is_finite()) {
        Some(bad) => Err(format!("{what} component {bad} is not finite")),
        None => Ok(values),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn statements_read_their_numbers_and_names() {
        assert_eq!(
            statement("v 1 2 3 0.5").unwrap(),
            Some(Statement::Position(Vec3::new(1.0, 2.0, 3.0)))
        );
        assert_eq!(
            statement("vt 0.25").unwrap(),
            Some(Statement::TexCoord([0.25, 0.0]))
        );
        assert_eq!(
            statement("g  left   wall ").unwrap(),
            Some(Statement::Group("left wall".into()))
        );
        assert_eq!(
            statement("g").unwrap(),
            Some(Statement::Group("default".into()))
        );
        assert_eq!(statement("s off").unwrap(), None);
        let Some(Statement::Face(corners)) = statement("f 1/2/3 -1//2 4").unwrap() else {
            panic!("a face");
        };
        assert_eq!(
            corners[1],
            RawCorner {
                token: "-1//2",
                position: "-1",
                uv: None,
                normal: Some("2")
            }
        );
    }

    #[test]
    fn comments_and_blank_lines_are_skipped_with_line_numbers_kept() {
        let read: Vec<_> = lines("# head\n\nv 0 0 0 # tail\n  \ng a\n").collect();
        assert_eq!(read, [(3, "v 0 0 0"), (5, "g a")]);
    }
}
