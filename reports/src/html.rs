//! A self-contained HTML report page: figures inlined as base64 PNG, tables as HTML
//! tables, the scenario as text. One file that can be mailed or archived as a CI artifact.

use base64::Engine as _;
use std::fmt::Write as _;

/// One piece of a section.
#[derive(Debug, Clone, PartialEq)]
pub enum Block {
    /// A paragraph of plain text.
    Paragraph(String),
    /// A PNG figure with its caption.
    Figure {
        /// Caption.
        caption: String,
        /// The PNG file's bytes.
        png: Vec<u8>,
    },
    /// A table: a header row and body rows of plain text.
    Table {
        /// Column names.
        header: Vec<String>,
        /// Rows.
        rows: Vec<Vec<String>>,
    },
    /// Preformatted text (JSON, a log excerpt), folded away under its caption.
    Code {
        /// What it is.
        caption: String,
        /// The text.
        text: String,
    },
}

/// A titled section.
#[derive(Debug, Clone, PartialEq)]
pub struct Section {
    /// Heading.
    pub heading: String,
    /// Content.
    pub blocks: Vec<Block>,
}

/// A page.
#[derive(Debug, Clone, PartialEq)]
pub struct Page {
    /// Title.
    pub title: String,
    /// One line under the title (what produced it).
    pub subtitle: String,
    /// Sections in order.
    pub sections: Vec<Section>,
    /// Lines of the footer: where the results came from (the output directory's
    /// provenance), empty for none.
    pub footer: Vec<String>,
}

/// Escape text for HTML element content and attribute values.
pub fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// The blocks of a markdown text of pipe tables and paragraphs (what
/// [`crate::table::markdown`] writes): each table a [`Block::Table`], each other line a
/// [`Block::Paragraph`].
pub fn blocks_from_markdown(md: &str) -> Vec<Block> {
    let cells = |line: &str| -> Vec<String> {
        line.trim()
            .trim_matches('|')
            .split('|')
            .map(|c| c.trim().to_string())
            .collect()
    };
    let mut out = Vec::new();
    let mut table: Option<(Vec<String>, Vec<Vec<String>>)> = None;
    for line in md.lines() {
        let t = line.trim();
        if t.starts_with('|') {
            let row = cells(t);
            match &mut table {
                None => table = Some((row, Vec::new())),
                Some(_)
                    if row
                        .iter()
                        .all(|c| c.chars().all(|ch| ch == '-' || ch == ':')) => {}
                Some((_, rows)) => rows.push(row),
            }
            continue;
        }
        if let Some((header, rows)) = table.take() {
            out.push(Block::Table { header, rows });
        }
        if !t.is_empty() {
            out.push(Block::Paragraph(t.to_string()));
        }
    }
    if let Some((header, rows)) = table {
        out.push(Block::Table { header, rows });
    }
    out
}

const STYLE: &str =
    "body{font-family:sans-serif;max-width:1320px;margin:2em auto;padding:0 1em;color:#222}\
h1{margin-bottom:0.2em}.sub{color:#666;margin-top:0}\
figure{margin:1.5em 0}figure img{max-width:100%;border:1px solid #ddd}\
figcaption{color:#444;font-size:0.95em;margin-top:0.4em}\
.wide{max-width:100%;overflow-x:auto}\
footer{margin-top:3em;border-top:1px solid #ddd;color:#666;font-size:0.85em;overflow-wrap:anywhere}\
table{border-collapse:collapse;margin:1em 0;font-size:0.9em}\
th,td{border:1px solid #ccc;padding:0.25em 0.6em;text-align:right}\
th{background:#f3f3f3}td:first-child,th:first-child{text-align:left}\
pre{background:#f7f7f7;padding:1em;overflow:auto;max-height:40em}";

/// The page as one HTML document.
pub fn render(page: &Page) -> String {
    let b64 = base64::engine::general_purpose::STANDARD;
    let mut s = String::new();
    let _ = write!(
        s,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n<h1>{}</h1>\n<p class=\"sub\">{}</p>\n",
        escape(&page.title),
        escape(&page.title),
        escape(&page.subtitle)
    );
    for section in &page.sections {
        let _ = writeln!(s, "<h2>{}</h2>", escape(&section.heading));
        for block in &section.blocks {
            match block {
                Block::Paragraph(text) => {
                    let _ = writeln!(s, "<p>{}</p>", escape(text));
                }
                Block::Figure { caption, png } => {
                    let _ = writeln!(
                        s,
                        "<figure><img alt=\"{}\" src=\"data:image/png;base64,{}\"><figcaption>{}</figcaption></figure>",
                        escape(caption),
                        b64.encode(png),
                        escape(caption)
                    );
                }
                Block::Table { header, rows } => {
                    s.push_str("<div class=\"wide\"><table>\n<tr>");
                    for h in header {
                        let _ = write!(s, "<th>{}</th>", escape(h));
                    }
                    s.push_str("</tr>\n");
                    for row in rows {
                        s.push_str("<tr>");
                        for cell in row {
                            let _ = write!(s, "<td>{}</td>", escape(cell));
                        }
                        s.push_str("</tr>\n");
                    }
                    s.push_str("</table></div>\n");
                }
                Block::Code { caption, text } => {
                    let _ = writeln!(
                        s,
                        "<details><summary>{}</summary><pre>{}</pre></details>",
                        escape(caption),
                        escape(text)
                    );
                }
            }
        }
    }
    if !page.footer.is_empty() {
        s.push_str("<footer>");
        for line in &page.footer {
            let _ = write!(s, "<p>{}</p>", escape(line));
        }
        s.push_str("</footer>\n");
    }
    s.push_str("</body>\n</html>\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn markdown_tables_become_tables() {
        let blocks = blocks_from_markdown(
            "| a | b |\n|---|---|\n| 1 | 2 |\n| 3 | 4 |\n\nnote\n| c |\n|---|\n| 5 |\n",
        );
        assert_eq!(
            blocks,
            vec![
                Block::Table {
                    header: vec!["a".into(), "b".into()],
                    rows: vec![vec!["1".into(), "2".into()], vec!["3".into(), "4".into()]],
                },
                Block::Paragraph("note".into()),
                Block::Table {
                    header: vec!["c".into()],
                    rows: vec![vec!["5".into()]],
                },
            ]
        );
    }

    #[test]
    fn inlines_figures_and_escapes_text() {
        let page = Page {
            title: "a <b> & c".into(),
            subtitle: "sub".into(),
            sections: vec![Section {
                heading: "h".into(),
                blocks: vec![
                    Block::Paragraph("x < y".into()),
                    Block::Figure {
                        caption: "fig".into(),
                        png: vec![0x89, b'P', b'N', b'G'],
                    },
                    Block::Table {
                        header: vec!["k".into(), "v".into()],
                        rows: vec![vec!["kp".into(), "0.2".into()]],
                    },
                    Block::Code {
                        caption: "scenario".into(),
                        text: "{\"a\": \"<\"}".into(),
                    },
                ],
            }],
            footer: vec!["paddysim 0.1 <commit>".into()],
        };
        let html = render(&page);
        assert!(html.contains("<footer><p>paddysim 0.1 &lt;commit&gt;</p></footer>"));
        assert!(html.contains("<title>a &lt;b&gt; &amp; c</title>"));
        assert!(html.contains("<p>x &lt; y</p>"));
        assert!(html.contains("src=\"data:image/png;base64,iVBORw==\""));
        assert!(html.contains("<td>kp</td><td>0.2</td>"));
        assert!(html.contains("{&quot;a&quot;: &quot;&lt;&quot;}"));
        assert!(!html.contains("src=\"http"), "nothing is fetched");
    }
}
