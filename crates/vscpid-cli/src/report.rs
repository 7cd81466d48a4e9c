//! Reports as a small list of blocks rendered to Markdown and to one self-contained HTML page.
//!
//! The HTML page inlines every SVG figure and its CSS; it references no external resource.

use std::fmt::Write as _;

use vscpid_output::escape::html as escape;
use vscpid_paper::verdict::{ClaimOutcome, Verdict};

/// One element of a report.
#[derive(Clone, Debug, PartialEq)]
pub enum Block {
    /// A heading of level 1..=4.
    Heading(u8, String),
    /// A paragraph of prose: plain text in which `` `…` `` is inline code and `**…**` bold
    /// (see [`inline`]).
    Para(String),
    /// A bulleted list of prose items (as [`Block::Para`]).
    List(Vec<String>),
    /// A table: header and rows of cells.
    Table {
        /// Column names.
        header: Vec<String>,
        /// Rows of cells (each as long as the header).
        rows: Vec<Vec<String>>,
    },
    /// Preformatted text (e.g. the Theorem 1 table).
    Pre(String),
    /// An SVG figure: caption, file name next to the report, SVG document.
    Figure {
        /// Caption.
        caption: String,
        /// File name of the SVG, relative to the report.
        file: String,
        /// The SVG document, inlined in HTML.
        svg: String,
    },
}

/// A report: a title and blocks.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Report {
    /// Title (the HTML `<title>` and the top heading).
    pub title: String,
    /// Content.
    pub blocks: Vec<Block>,
}

impl Report {
    /// A report titled `title`.
    pub fn new(title: impl Into<String>) -> Self {
        Self {
            title: title.into(),
            blocks: Vec::new(),
        }
    }

    /// Appends a block.
    pub fn push(&mut self, block: Block) {
        self.blocks.push(block);
    }

    /// Renders Markdown. The blocks hold plain text: it is escaped
    /// ([`vscpid_output::escape::markdown`]), so names and messages show as written, except
    /// the inline code and bold of prose ([`inline`]); a preformatted block gets a fence its
    /// text cannot close.
    pub fn to_markdown(&self) -> String {
        use vscpid_output::escape::{markdown as md, markdown_fence};
        let mut out = format!("# {}\n\n", md(&self.title));
        for b in &self.blocks {
            match b {
                Block::Heading(level, text) => {
                    let hashes = "#".repeat(usize::from((*level).clamp(1, 6)));
                    let _ = writeln!(out, "{hashes} {}\n", md(text));
                }
                Block::Para(text) => {
                    let _ = writeln!(out, "{}\n", prose_markdown(text));
                }
                Block::List(items) => {
                    for i in items {
                        let _ = writeln!(out, "- {}", prose_markdown(i));
                    }
                    out.push('\n');
                }
                Block::Table { header, rows } => {
                    let cell = |s: &String| md(s);
                    let _ = writeln!(
                        out,
                        "| {} |",
                        header.iter().map(cell).collect::<Vec<_>>().join(" | ")
                    );
                    let _ = writeln!(out, "|{}", " --- |".repeat(header.len()));
                    for r in rows {
                        let _ = writeln!(
                            out,
                            "| {} |",
                            r.iter().map(cell).collect::<Vec<_>>().join(" | ")
                        );
                    }
                    out.push('\n');
                }
                Block::Pre(text) => {
                    let fence = markdown_fence(text);
                    let _ = writeln!(out, "{fence}text\n{}\n{fence}\n", text.trim_end());
                }
                Block::Figure { caption, file, .. } => {
                    let _ = writeln!(out, "![{}]({file})\n", md(caption));
                }
            }
        }
        out
    }

    /// Renders one self-contained HTML page.
    pub fn to_html(&self) -> String {
        let mut out = String::new();
        let _ = write!(
            out,
            "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
             <title>{}</title>\n<style>{CSS}</style>\n</head>\n<body>\n<h1>{}</h1>\n",
            escape(&self.title),
            escape(&self.title)
        );
        for b in &self.blocks {
            match b {
                Block::Heading(level, text) => {
                    let l = (*level).clamp(1, 6);
                    let _ = writeln!(out, "<h{l}>{}</h{l}>", escape(text));
                }
                Block::Para(text) => {
                    let _ = writeln!(out, "<p>{}</p>", prose_html(text));
                }
                Block::List(items) => {
                    out.push_str("<ul>\n");
                    for i in items {
                        let _ = writeln!(out, "<li>{}</li>", prose_html(i));
                    }
                    out.push_str("</ul>\n");
                }
                Block::Table { header, rows } => {
                    out.push_str("<table>\n<thead><tr>");
                    for h in header {
                        let _ = write!(out, "<th>{}</th>", escape(h));
                    }
                    out.push_str("</tr></thead>\n<tbody>\n");
                    for r in rows {
                        out.push_str("<tr>");
                        for c in r {
                            match class_of(c) {
                                "" => {
                                    let _ = write!(out, "<td>{}</td>", escape(c));
                                }
                                class => {
                                    let _ = write!(out, "<td class=\"{class}\">{}</td>", escape(c));
                                }
                            }
                        }
                        out.push_str("</tr>\n");
                    }
                    out.push_str("</tbody>\n</table>\n");
                }
                Block::Pre(text) => {
                    let _ = writeln!(out, "<pre>{}</pre>", escape(text.trim_end()));
                }
                Block::Figure { caption, svg, .. } => {
                    let _ = writeln!(
                        out,
                        "<figure>\n{}\n<figcaption>{}</figcaption>\n</figure>",
                        strip_xml_declaration(svg),
                        escape(caption)
                    );
                }
            }
        }
        out.push_str("</body>\n</html>\n");
        out
    }
}

/// A piece of prose text.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Span<'a> {
    /// Plain text.
    Text(&'a str),
    /// Inline code (a file, a key, a command).
    Code(&'a str),
    /// Bold text.
    Strong(&'a str),
}

/// Splits prose into plain text, inline code (between single backticks) and bold (between
/// `**`). A backtick or `**` without its closing partner is plain text; nothing nests.
pub fn inline(text: &str) -> Vec<Span<'_>> {
    let mut spans = Vec::new();
    let mut rest = text;
    let mut plain = 0;
    while plain < rest.len() {
        let tail = &rest[plain..];
        let found = if let Some(body) = tail.strip_prefix("**") {
            body.find("**")
                .filter(|&n| n > 0)
                .map(|n| (Span::Strong(&body[..n]), n + 4))
        } else if let Some(body) = tail.strip_prefix('`') {
            body.find('`')
                .filter(|&n| n > 0)
                .map(|n| (Span::Code(&body[..n]), n + 2))
        } else {
            None
        };
        match found {
            Some((span, len)) => {
                if plain > 0 {
                    spans.push(Span::Text(&rest[..plain]));
                }
                spans.push(span);
                rest = &rest[plain + len..];
                plain = 0;
            }
            None => plain += tail.chars().next().map_or(1, char::len_utf8),
        }
    }
    if !rest.is_empty() {
        spans.push(Span::Text(rest));
    }
    spans
}

/// Prose as Markdown: text escaped, code as a code span (its text is shown literally by
/// every renderer), bold as `**…**` around escaped text.
fn prose_markdown(text: &str) -> String {
    use vscpid_output::escape::markdown as md;
    inline(text)
        .into_iter()
        .map(|s| match s {
            Span::Text(t) => md(t),
            Span::Code(c) => format!("`{}`", c.replace(['\n', '\r'], " ")),
            Span::Strong(b) => format!("**{}**", md(b)),
        })
        .collect()
}

/// Prose as HTML: every part escaped, code in `<code>`, bold in `<strong>`.
fn prose_html(text: &str) -> String {
    inline(text)
        .into_iter()
        .map(|s| match s {
            Span::Text(t) => escape(t),
            Span::Code(c) => format!("<code>{}</code>", escape(c)),
            Span::Strong(b) => format!("<strong>{}</strong>", escape(b)),
        })
        .collect()
}

const CSS: &str = "body{font-family:sans-serif;max-width:1000px;margin:2em auto;padding:0 1em;\
color:#222;line-height:1.45}table{border-collapse:collapse;margin:1em 0;font-size:0.9em;\
display:block;max-width:100%;overflow-x:auto}\
th,td{border:1px solid #bbb;padding:0.25em 0.5em;text-align:right}th{background:#eee}\
td:first-child,th:first-child{text-align:left}pre{background:#f6f6f6;padding:0.8em;\
overflow-x:auto;font-size:0.85em}figure{margin:1.5em 0}figure svg{max-width:100%;height:auto}\
figcaption{font-style:italic;color:#555}code{background:#f0f0f0;padding:0 0.2em}td.holds{background:#d7f5d7}\
td.partly{background:#fff3c4}td.doesnothold{background:#f8d4d4}";

/// Colours verdict cells in the HTML tables.
fn class_of(cell: &str) -> &'static str {
    match cell {
        "holds" => "holds",
        "partly" => "partly",
        "does not hold" => "doesnothold",
        _ => "",
    }
}

/// A number for tables: 4 decimals in `[1e-3, 1e5)`, scientific outside, `0` for zero (the
/// simulator's message format, `vscpid_sim::outcome::fmt_num`).
pub fn num(v: f64) -> String {
    vscpid_sim::outcome::fmt_num(v)
}

fn strip_xml_declaration(svg: &str) -> &str {
    let s = svg.trim_start();
    if s.starts_with("<?xml") {
        if let Some(end) = s.find("?>") {
            return s[end + 2..].trim_start();
        }
    }
    s
}

/// The summary table of verdicts: one row per claim, one column per model.
pub fn verdict_summary(models: &[(&str, &[ClaimOutcome])]) -> Block {
    let mut header = vec!["claim".to_string()];
    header.extend(models.iter().map(|(m, _)| format!("model {m}")));
    let n = models.iter().map(|(_, c)| c.len()).max().unwrap_or(0);
    let rows = (0..n)
        .map(|i| {
            let mut row = Vec::new();
            let first = models.iter().find_map(|(_, c)| c.get(i));
            row.push(first.map_or(String::new(), |c| format!("{}. {}", c.number, c.title)));
            for (_, claims) in models {
                row.push(claims.get(i).map_or("-".into(), |c| c.verdict.to_string()));
            }
            row
        })
        .collect();
    Block::Table { header, rows }
}

/// The blocks that state one claim's rule, verdict and deciding numbers.
pub fn claim_blocks(model: &str, claim: &ClaimOutcome) -> Vec<Block> {
    let mut blocks = vec![
        Block::Heading(
            4,
            format!("Claim {} ({model} model): {}", claim.number, claim.title),
        ),
        Block::Para(format!(
            "Verdict: {} ({} of {} checks pass).",
            claim.verdict,
            claim.checks.iter().filter(|c| c.passed).count(),
            claim.checks.len()
        )),
        Block::Para(format!("Rule: {}", claim.rule)),
        Block::List(
            claim
                .checks
                .iter()
                .map(|c| {
                    format!(
                        "[{}] {}",
                        if c.passed { "pass" } else { "FAIL" },
                        c.description
                    )
                })
                .collect(),
        ),
    ];
    if !claim.notes.is_empty() {
        blocks.push(Block::List(
            claim.notes.iter().map(|n| format!("Note: {n}")).collect(),
        ));
    }
    blocks
}

/// Counts verdicts (for the CLI's closing line).
pub fn count_verdicts<'a>(claims: impl Iterator<Item = &'a ClaimOutcome>) -> [usize; 3] {
    let mut n = [0; 3];
    for c in claims {
        n[match c.verdict {
            Verdict::Holds => 0,
            Verdict::Partly => 1,
            Verdict::DoesNotHold => 2,
        }] += 1;
    }
    n
}

#[cfg(test)]
mod tests {
    use super::*;
    use vscpid_paper::verdict::Check;

    fn sample() -> Report {
        let mut r = Report::new("T <1>");
        r.push(Block::Heading(2, "Metrics".into()));
        r.push(Block::Para("a & b".into()));
        r.push(Block::Table {
            header: vec!["run".into(), "rmse [mm]".into()],
            rows: vec![vec!["pid|x".into(), "1.0".into()]],
        });
        r.push(Block::Pre("C1 ok".into()));
        r.push(Block::Figure {
            caption: "Fig".into(),
            file: "fig.svg".into(),
            svg: "<?xml version=\"1.0\"?>\n<svg><text>time [s]</text></svg>".into(),
        });
        r
    }

    #[test]
    fn numbers_are_compact() {
        assert_eq!(num(0.0), "0");
        assert_eq!(num(1.23456), "1.2346");
        assert_eq!(num(3.8e17), "3.800e17");
        assert_eq!(num(-2.5e-5), "-2.500e-5");
        assert_eq!(num(f64::INFINITY), "inf");
    }

    #[test]
    fn markdown_has_tables_and_links() {
        let md = sample().to_markdown();
        // Plain text: markup in it is shown, not rendered.
        assert!(md.starts_with("# T &lt;1&gt;"));
        assert!(md.contains("| run | rmse [mm] |"));
        assert!(md.contains("pid\\|x"));
        assert!(md.contains("![Fig](fig.svg)"));
        assert!(md.contains("```text\nC1 ok\n```"));
    }

    #[test]
    fn html_is_self_contained_and_escaped() {
        let html = sample().to_html();
        assert!(html.contains("<title>T &lt;1&gt;</title>"));
        assert!(html.contains("a &amp; b"));
        assert!(html.contains("<svg><text>time [s]</text></svg>"));
        assert!(!html.contains("<?xml"));
        assert!(!html.contains("src="));
        assert!(!html.contains("href="));
        assert!(!html.contains("fig.svg"));
    }

    #[test]
    fn prose_code_and_bold_render_as_markup_and_stay_escaped() {
        assert_eq!(
            inline("a `b` **c** `d"),
            vec![
                Span::Text("a "),
                Span::Code("b"),
                Span::Text(" "),
                Span::Strong("c"),
                Span::Text(" `d"),
            ]
        );
        let mut r = Report::new("x");
        r.push(Block::Para(
            "Run `vscpid claims --out <DIR>` for **all & more**; a lone ` stays.".into(),
        ));
        r.push(Block::List(vec!["**Failed** `a|b`".into()]));
        let html = r.to_html();
        assert!(
            html.contains(
                "<p>Run <code>vscpid claims --out &lt;DIR&gt;</code> for \
                 <strong>all &amp; more</strong>; a lone ` stays.</p>"
            ),
            "{html}"
        );
        assert!(html.contains("<li><strong>Failed</strong> <code>a|b</code></li>"));
        let body = &html[html.find("<body>").unwrap()..];
        assert!(!body.contains("**"), "{body}");
        let md = r.to_markdown();
        assert!(
            md.contains(
                "Run `vscpid claims --out <DIR>` for **all &amp; more**; a lone \\` stays."
            ),
            "{md}"
        );
        assert!(md.contains("- **Failed** `a|b`"));
    }

    #[test]
    fn claims_render_verdict_rule_and_numbers() {
        let c = ClaimOutcome {
            number: 3,
            title: "faster",
            rule: "RULE",
            verdict: Verdict::Partly,
            checks: vec![
                Check {
                    description: "a 1 < b 2".into(),
                    passed: true,
                },
                Check {
                    description: "c 3 not < d 2".into(),
                    passed: false,
                },
            ],
            notes: vec!["PID diverged".into()],
        };
        let mut r = Report::new("x");
        r.push(verdict_summary(&[("paper", std::slice::from_ref(&c))]));
        r.blocks.extend(claim_blocks("paper", &c));
        let md = r.to_markdown();
        assert!(md.contains("| 3. faster | partly |"));
        assert!(md.contains("Verdict: partly (1 of 2 checks pass)."));
        assert!(md.contains("Rule: RULE"));
        assert!(md.contains("[FAIL] c 3 not &lt; d 2"), "{md}");
        assert!(md.contains("Note: PID diverged"));
        let html = r.to_html();
        assert!(html.contains("<td class=\"partly\">partly</td>"));
        assert_eq!(count_verdicts([c].iter()), [0, 1, 0]);
    }
}
