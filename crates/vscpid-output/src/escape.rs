//! Text put into the Markdown and HTML files vscpid writes: scenario, controller and metric
//! names and messages are the user's text and must show as written, never as markup (a
//! controller named `<script>…` or `[x](javascript:…)` is shown, not run or linked).

/// `s` as HTML text: `&`, `<`, `>` and `"` as entities.
pub fn html(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            _ => out.push(c),
        }
    }
    out
}

/// `s` as Markdown text on one line, shown as written and unable to inject anything: HTML's
/// `&`, `<`, `>` as entities (Markdown renderers pass raw HTML through); `\`, `` ` `` and `|`
/// backslash-escaped (CommonMark §2.4: no escape, code span or table cell of the text's own);
/// `]` escaped where a link, an image or a link definition would start (`](`, `][`, `]:`), so
/// the text never links anywhere; line breaks as spaces, so it cannot start a block of its own.
/// Emphasis characters are left alone: they can change how a name looks, not what the page does.
pub fn markdown(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    let mut chars = s.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '\\' | '`' | '|' => {
                out.push('\\');
                out.push(c);
            }
            ']' if matches!(chars.peek(), Some('(' | '[' | ':')) => out.push_str("\\]"),
            '\n' | '\r' => out.push(' '),
            _ => out.push(c),
        }
    }
    out
}

/// A Markdown code fence that `text` cannot close: one backtick more than its longest run
/// (at least three).
pub fn markdown_fence(text: &str) -> String {
    let mut longest = 0;
    let mut run = 0;
    for c in text.chars() {
        if c == '`' {
            run += 1;
            longest = longest.max(run);
        } else {
            run = 0;
        }
    }
    "`".repeat((longest + 1).max(3))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn markup_in_names_is_shown_as_text() {
        assert_eq!(
            html("<script>alert(\"x\")</script> & co"),
            "&lt;script&gt;alert(&quot;x&quot;)&lt;/script&gt; &amp; co"
        );
        assert_eq!(
            markdown("<b>PID</b> [x](javascript:1) [y]: u ![i][r] | `c`\n- item"),
            "&lt;b&gt;PID&lt;/b&gt; [x\\](javascript:1) [y\\]: u ![i\\][r] \\| \\`c\\` - item"
        );
        assert_eq!(markdown("rmse [mm] of a_b *c*"), "rmse [mm] of a_b *c*");
        assert_eq!(markdown("PID 1"), "PID 1");
        assert_eq!(markdown_fence("a ``` b ```` c"), "`````");
        assert_eq!(markdown_fence("none"), "```");
    }
}
