//! The page and the shipped problems, inside the binary: the designer
//! works offline, with no build step (plain HTML, JavaScript and CSS in web/).

/// The shipped problems the page can start from, keyed by file name.
pub const PROBLEMS: [(&str, &str); 5] = [
    (
        "gems_default.json",
        include_str!("../../problems/gems_default.json"),
    ),
    (
        "crutch_tip.json",
        include_str!("../../problems/crutch_tip.json"),
    ),
    (
        "bench_recover_ks2.json",
        include_str!("../../problems/bench_recover_ks2.json"),
    ),
    (
        "board_back_design.json",
        include_str!("../../problems/board_back_design.json"),
    ),
    (
        "robust/gems_default.json",
        include_str!("../../problems/robust/gems_default.json"),
    ),
];

/// The page's files: (path, content type, bytes).
const FILES: [(&str, &str, &[u8]); 4] = [
    (
        "/",
        "text/html; charset=utf-8",
        include_bytes!("../../web/index.html"),
    ),
    (
        "/app.js",
        "text/javascript; charset=utf-8",
        include_bytes!("../../web/app.js"),
    ),
    (
        "/plots.js",
        "text/javascript; charset=utf-8",
        include_bytes!("../../web/plots.js"),
    ),
    (
        "/style.css",
        "text/css; charset=utf-8",
        include_bytes!("../../web/style.css"),
    ),
];

/// The shipped problems as one JSON object, file name → problem.
fn problems_json() -> Vec<u8> {
    let mut out = String::from("{");
    for (i, (name, text)) in PROBLEMS.iter().enumerate() {
        if i > 0 {
            out.push(',');
        }
        out.push_str(&format!("{}:{}", serde_json::Value::from(*name), text));
    }
    out.push('}');
    out.into_bytes()
}

/// The content type and bytes at `path`, if the page has it.
pub fn asset(path: &str) -> Option<(&'static str, std::borrow::Cow<'static, [u8]>)> {
    if path == "/problems.json" {
        return Some(("application/json", problems_json().into()));
    }
    let path = if path == "/index.html" { "/" } else { path };
    FILES
        .iter()
        .find(|(p, _, _)| *p == path)
        .map(|(_, t, b)| (*t, std::borrow::Cow::Borrowed(*b)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_problems_are_one_json_object() {
        let v: serde_json::Value = serde_json::from_slice(&problems_json()).unwrap();
        assert_eq!(v.as_object().unwrap().len(), PROBLEMS.len());
        assert!(v["bench_recover_ks2.json"]["design"].is_object());
    }
}
