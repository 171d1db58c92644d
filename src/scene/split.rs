//! Splitting a scene text into its `[[shapes]]` tables and everything else, so that the loader
//! parses and builds one shape at a time instead of holding the whole spanned document.
//!
//! toml's [`toml::de::DeTable::parse`] keeps every token (24 bytes each), every parser event
//! and the spanned tree of the whole file at once: about 5 KB per `[[shapes]]` table of four
//! corners, far more than the shape itself. A `[[shapes]]` table is independent of the rest of
//! the file, so [`split`] cuts the text, with toml's own lexer (strings, comments and brackets
//! lexed as TOML lexes them), at its top-level headers: each run of a `[[shapes]]` header and
//! the `[shapes.…]` / `[[shapes.…]]` sub-tables after it is one shape; all other sections, in
//! order, are the rest. The rest is parsed as a document; each shape's text is parsed alone
//! when its turn comes, then dropped.
//!
//! Anything this cannot split with certainty (a `shapes` header that is not `[[shapes]]` or
//! one of its sub-tables, a quoted header key, unbalanced brackets) gives `None`, and the loader
//! parses the whole document as before; so does any error on the split path, so that every
//! message (line, column, key path) is the whole document's.

use std::ops::Range;

use toml_parser::lexer::TokenKind;
use toml_parser::Source;

/// A scene text cut into its shapes and the rest.
#[derive(Debug, PartialEq)]
pub(super) struct Split {
    /// Every section that is not part of a shape, in file order.
    pub rest: String,
    /// Each `[[shapes]]` table with its sub-tables: byte ranges of the text, in file order.
    pub shapes: Vec<Range<usize>>,
}

/// Cuts `text` (see the module doc); `None` when it has no `[[shapes]]` table or cannot be cut
/// with certainty.
pub(super) fn split(text: &str) -> Option<Split> {
    let mut tokens = Source::new(text).lex().peekable();
    // Sections: (start, is a shape), in order; a section ends where the next starts.
    let mut sections: Vec<(usize, bool)> = vec![(0, false)];
    let mut shape_count = 0usize;
    let mut depth = 0usize;
    let mut line_start = true;
    while let Some(t) = tokens.next() {
        match t.kind() {
            TokenKind::Eof => break,
            TokenKind::Newline => {
                line_start = depth == 0;
                continue;
            }
            TokenKind::Whitespace | TokenKind::Comment => continue,
            TokenKind::LeftSquareBracket if line_start && depth == 0 => {
                // A header: `[` or `[[`, then its first key.
                let start = t.span().start();
                let double = tokens.next_if(|t| t.kind() == TokenKind::LeftSquareBracket).is_some();
                while tokens.next_if(|t| t.kind() == TokenKind::Whitespace).is_some() {}
                let first = tokens.next()?;
                if first.kind() != TokenKind::Atom {
                    return None;
                }
                let name = &text[first.span().start()..first.span().end()];
                while tokens.next_if(|t| t.kind() == TokenKind::Whitespace).is_some() {}
                let dotted = tokens.next_if(|t| t.kind() == TokenKind::Dot).is_some();
                let in_shape = sections.last().is_some_and(|s| s.1);
                if name == "shapes" {
                    if double && !dotted {
                        sections.push((start, true));
                        shape_count += 1;
                    } else if !(dotted && in_shape) {
                        return None;
                    }
                } else {
                    sections.push((start, false));
                }
                // The rest of the header line (its closing brackets) is not a value.
                while tokens.next_if(|t| !matches!(t.kind(), TokenKind::Newline | TokenKind::Eof)).is_some() {
                }
                continue;
            }
            TokenKind::LeftSquareBracket | TokenKind::LeftCurlyBracket => depth += 1,
            TokenKind::RightSquareBracket | TokenKind::RightCurlyBracket => depth = depth.checked_sub(1)?,
            _ => {}
        }
        line_start = false;
    }
    if depth != 0 || shape_count == 0 {
        return None;
    }
    let mut rest = String::new();
    let mut shapes = Vec::with_capacity(shape_count);
    // Merge neighbouring sections of the same kind; shapes stay one range each.
    for (i, &(start, shape)) in sections.iter().enumerate() {
        let end = sections.get(i + 1).map_or(text.len(), |s| s.0);
        if shape {
            shapes.push(start..end);
        } else {
            rest.push_str(&text[start..end]);
        }
    }
    // A shape's sub-table headers were not pushed as sections, so each shape range runs to the
    // next section: exactly its run.
    Some(Split { rest, shapes })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shapes_and_their_sub_tables_are_cut_out_in_order() {
        let text = "a = [\n[1]]\n[camera]\nfov = 1\n[[shapes]]\nx = \"[[shapes]]\"\n[shapes.transform]\n\
                    y = 1\n[materials.m]\n# [[shapes]]\nz = { w = [1] }\n[[ shapes ]]\nv = [\n  [0]\n]\n";
        let s = split(text).unwrap();
        assert_eq!(s.rest, "a = [\n[1]]\n[camera]\nfov = 1\n[materials.m]\n# [[shapes]]\nz = { w = [1] }\n");
        let shapes: Vec<&str> = s.shapes.iter().map(|r| &text[r.clone()]).collect();
        assert_eq!(
            shapes,
            [
                "[[shapes]]\nx = \"[[shapes]]\"\n[shapes.transform]\ny = 1\n",
                "[[ shapes ]]\nv = [\n  [0]\n]\n"
            ]
        );
    }

    #[test]
    fn what_cannot_be_cut_with_certainty_is_left_whole() {
        for text in [
            "[camera]\n",                                 // no shapes
            "[shapes]\n",                                 // a table, not an array of tables
            "[[shapes]]\n[camera]\n[shapes.transform]\n", // a sub-table after another section
            "[[\"shapes\"]]\n",                           // a quoted key
            "[[shapes]]\nv = [1\n",                       // unbalanced
            "[[shapes]]\nv = ]\n",                        // unbalanced
        ] {
            assert_eq!(split(text), None, "{text:?}");
        }
    }
}

#[cfg(test)]
mod equivalence {
    use std::path::Path;

    use super::super::{parse_split, parse_whole};
    use super::split;

    /// Both paths, compared by their full `Debug` form (every float printed exactly).
    fn same(text: &str, path: &Path) {
        let base = path.parent().unwrap();
        let cut = split(text).unwrap_or_else(|| panic!("{}: not cut", path.display()));
        let by_shape = parse_split(text, &cut, path, base).unwrap_or_else(|| panic!("{}", path.display()));
        let whole = parse_whole(text, path, base).unwrap();
        assert_eq!(format!("{by_shape:?}"), format!("{whole:?}"), "{}", path.display());
    }

    /// Every shipped scene loads shape by shape exactly as it loads as one document.
    #[test]
    fn shipped_scenes_load_the_same_shape_by_shape() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
        let mut count = 0;
        for dir in std::fs::read_dir(&root).unwrap() {
            for file in std::fs::read_dir(dir.unwrap().path()).unwrap() {
                let path = file.unwrap().path();
                if path.extension().is_some_and(|e| e == "toml") {
                    same(&std::fs::read_to_string(&path).unwrap(), &path);
                    count += 1;
                }
            }
        }
        assert!(count >= 9, "{count} scenes");
    }

    /// Shapes between other tables, with sub-tables and arrays of sub-tables, load the same.
    #[test]
    fn interleaved_tables_and_sub_tables_load_the_same() {
        let text = "[camera]\nfrom = [0, 0, 5]\nto = [0, 0, 0]\nfov = 40\n\
                    [[shapes]]\ntype = \"box\"\nname = \"a\"\nmaterial = \"m\"\n\
                    [shapes.transform]\ntranslate = [1, 0, 0]\nscale = 0.5\n\
                    [materials.m]\nalbedo = 0.5\n\
                    [[shapes]]\ntype = \"quad\"\nmaterial = \"light\"\n\
                    vertices = [\n  [0, 1, 0],\n  [1, 1, 0],\n  [1, 1, 1],\n  [0, 1, 1],\n]\n\
                    [[lights]]\ntype = \"point\"\nposition = [0, 3, 0]\nintensity = [1, 1, 1]\n\
                    [materials.light]\nemission = [2, 2, 2]\n\
                    [[shapes]]\ntype = \"icosphere\"\nsubdivisions = 1\nmaterial = \"m\"\n\
                    [shapes.motion]\ninterpolation = \"matrix\"\n\
                    [[shapes.motion.keys]]\ntranslate = [0, 0, 0]\n\
                    [[shapes.motion.keys]]\ntranslate = [0, 1, 0]\n";
        assert_eq!(split(text).unwrap().shapes.len(), 3);
        same(text, Path::new("interleaved.toml"));
    }
}
