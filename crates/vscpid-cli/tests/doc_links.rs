//! Every relative link and `#anchor` in README.md, CHANGELOG.md and docs/*.md resolves: the
//! file or folder exists, and an anchor names a heading of the target Markdown file (GitHub's
//! rule: lower case, punctuation other than `-` and `_` dropped, spaces as `-`, a repeated
//! heading suffixed `-1`, `-2`, …) or an explicit `id`/`name` attribute.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// The workspace root (two levels above this crate).
fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// GitHub's anchor of a heading's text (after inline markup is reduced to its text).
fn slug(text: &str) -> String {
    text.trim()
        .to_lowercase()
        .chars()
        .filter(|c| c.is_alphanumeric() || *c == ' ' || *c == '-' || *c == '_')
        .map(|c| if c == ' ' { '-' } else { c })
        .collect()
}

/// A heading's text as GitHub renders it: inline code keeps its text, a link its label, an
/// image its alt text; emphasis markers and HTML tags go.
fn heading_text(raw: &str) -> String {
    let mut out = String::new();
    let mut rest = raw;
    while let Some(c) = rest.chars().next() {
        if let Some(after) = rest.strip_prefix('[') {
            // `[label](target)` -> `label`
            if let Some(close) = after.find("](") {
                if let Some(end) = after[close + 2..].find(')') {
                    out.push_str(&after[..close]);
                    rest = &after[close + 2 + end + 1..];
                    continue;
                }
            }
        }
        if let Some(after) = rest.strip_prefix('<') {
            if let Some(end) = after.find('>') {
                rest = &after[end + 1..];
                continue;
            }
        }
        if c != '`' && c != '*' && c != '!' {
            out.push(c);
        }
        rest = &rest[c.len_utf8()..];
    }
    out
}

/// The lines of `text` outside fenced code blocks, with their numbers (from 1).
fn prose_lines(text: &str) -> Vec<(usize, &str)> {
    let mut fence: Option<&str> = None;
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let t = line.trim_start();
        let marker = if t.starts_with("```") {
            Some("```")
        } else if t.starts_with("~~~") {
            Some("~~~")
        } else {
            None
        };
        match (fence, marker) {
            (None, Some(m)) => fence = Some(m),
            (Some(f), Some(m)) if f == m => fence = None,
            (None, None) => out.push((i + 1, line)),
            _ => {}
        }
    }
    out
}

/// Removes inline code spans (`` `…` ``) from a line, so that links shown as code are not read.
fn without_code_spans(line: &str) -> String {
    let mut out = String::new();
    let mut inside = false;
    for c in line.chars() {
        if c == '`' {
            inside = !inside;
        } else if !inside {
            out.push(c);
        }
    }
    out
}

/// The anchors of a Markdown file: its headings' slugs (numbered as GitHub numbers repeats)
/// and the `id="…"` / `name="…"` attributes of its HTML.
fn anchors(text: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let mut seen = std::collections::BTreeMap::<String, usize>::new();
    for (_, line) in prose_lines(text) {
        let hashes = line.chars().take_while(|&c| c == '#').count();
        if (1..=6).contains(&hashes) && line[hashes..].starts_with(' ') {
            let base = slug(&heading_text(line[hashes..].trim().trim_end_matches('#')));
            let n = seen.entry(base.clone()).or_insert(0);
            out.insert(if *n == 0 {
                base.clone()
            } else {
                format!("{base}-{n}")
            });
            *n += 1;
        }
        for attr in ["id=\"", "name=\""] {
            let mut rest = line;
            while let Some(i) = rest.find(attr) {
                rest = &rest[i + attr.len()..];
                if let Some(end) = rest.find('"') {
                    out.insert(rest[..end].to_string());
                }
            }
        }
    }
    out
}

/// The link targets of a Markdown file with their line numbers: inline links and images
/// `[…](target)` and reference definitions `[…]: target`.
fn links(text: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    for (n, line) in prose_lines(text) {
        let line = without_code_spans(line);
        let mut rest = line.as_str();
        while let Some(i) = rest.find("](") {
            rest = &rest[i + 2..];
            let end = rest.find(')').unwrap_or(rest.len());
            // `[x](target "title")` -> `target`
            let target = rest[..end].split_whitespace().next().unwrap_or("");
            out.push((n, target.trim_matches(['<', '>']).to_string()));
            rest = &rest[end..];
        }
        let t = line.trim_start();
        if t.starts_with('[') {
            if let Some(i) = t.find("]: ") {
                if !t[..i].contains('(') {
                    let target = t[i + 3..].split_whitespace().next().unwrap_or("");
                    out.push((n, target.to_string()));
                }
            }
        }
    }
    out
}

/// The broken relative links of the Markdown file `file`, each as `file:line: target (why)`.
fn broken_links(file: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(file)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", file.display()));
    let dir = file.parent().expect("a file has a folder");
    let mut out = Vec::new();
    for (line, target) in links(&text) {
        let external = target.contains("://") || target.starts_with("mailto:");
        if target.is_empty() || external {
            continue;
        }
        let (path, anchor) = match target.split_once('#') {
            Some((p, a)) => (p, Some(a)),
            None => (target.as_str(), None),
        };
        let resolved = if path.is_empty() {
            file.to_path_buf()
        } else {
            dir.join(path)
        };
        let at = format!("{}:{line}: {target}", file.display());
        if !resolved.exists() {
            out.push(format!("{at} (no such file or folder)"));
            continue;
        }
        let Some(anchor) = anchor else { continue };
        if resolved.extension().is_some_and(|e| e == "md") {
            let target_text = std::fs::read_to_string(&resolved).unwrap_or_default();
            if !anchors(&target_text).contains(anchor) {
                out.push(format!("{at} (no heading with the anchor #{anchor})"));
            }
        }
    }
    out
}

/// README.md, CHANGELOG.md and every docs/*.md.
fn doc_files() -> Vec<PathBuf> {
    let root = root();
    let mut files = vec![root.join("README.md"), root.join("CHANGELOG.md")];
    let mut docs: Vec<PathBuf> = std::fs::read_dir(root.join("docs"))
        .expect("a docs folder")
        .map(|e| e.expect("a folder entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    docs.sort();
    files.extend(docs);
    files
}

#[test]
fn every_relative_link_and_anchor_in_the_docs_resolves() {
    let files = doc_files();
    assert!(files.len() > 5, "found only {files:?}");
    let broken: Vec<String> = files.iter().flat_map(|f| broken_links(f)).collect();
    assert!(
        broken.is_empty(),
        "{} broken links:\n{}",
        broken.len(),
        broken.join("\n")
    );
}

#[test]
fn anchors_follow_githubs_rule() {
    // Slugs as github.com renders them for these headings.
    let cases = [
        (
            "Cost model (`vscpid bench --cost-model`)",
            "cost-model-vscpid-bench---cost-model",
        ),
        (
            "Earlier runs of `bench/compare.py`",
            "earlier-runs-of-benchcomparepy",
        ),
        (
            "Where a batch's time goes: the plant side alone",
            "where-a-batchs-time-goes-the-plant-side-alone",
        ),
        ("A build for this CPU (AVX2)", "a-build-for-this-cpu-avx2"),
        ("Theorem 1, eq. (10)", "theorem-1-eq-10"),
        (
            "[`vscpid-sim`](crates/vscpid-sim) **batch**",
            "vscpid-sim-batch",
        ),
        ("snake_case and ρ", "snake_case-and-ρ"),
    ];
    for (heading, want) in cases {
        assert_eq!(slug(&heading_text(heading)), want, "{heading}");
    }
    let text = "# Usage\n\n## Usage\n\n```\n# not a heading\n```\n<a id=\"here\"></a>\n";
    let a = anchors(text);
    assert_eq!(
        a,
        ["here", "usage", "usage-1"]
            .map(String::from)
            .into_iter()
            .collect()
    );
}

#[test]
fn a_broken_link_or_anchor_is_reported_with_its_file_and_line() {
    let t = tempfile::tempdir().unwrap();
    std::fs::write(t.path().join("other.md"), "# Present heading\n").unwrap();
    let doc = t.path().join("doc.md");
    std::fs::write(
        &doc,
        "# Top\n\
         [fine](other.md#present-heading) [self](#top) [web](https://example.org/x)\n\
         [gone](missing.md)\n\
         `[shown as code](nowhere.md)`\n\
         [bad anchor](other.md#absent)\n\
         [bad self](#nothing)\n\
         [ref]: missing-too.md\n",
    )
    .unwrap();
    let broken = broken_links(&doc);
    let d = doc.display();
    assert_eq!(
        broken,
        [
            format!("{d}:3: missing.md (no such file or folder)"),
            format!("{d}:5: other.md#absent (no heading with the anchor #absent)"),
            format!("{d}:6: #nothing (no heading with the anchor #nothing)"),
            format!("{d}:7: missing-too.md (no such file or folder)"),
        ]
    );
}
