//! The page and its assets, built into the binary: no separate build step, nothing fetched
//! from elsewhere.

/// The page.
pub const INDEX_HTML: &str = include_str!("assets/index.html");
/// Its script.
pub const APP_JS: &str = include_str!("assets/app.js");
/// Its style sheet.
pub const STYLE_CSS: &str = include_str!("assets/style.css");

/// The content type and body served at `path` (`/`, `/index.html`, `/app.js`, `/style.css`).
pub fn asset(path: &str) -> (&'static str, &'static str) {
    match path {
        "/app.js" => ("text/javascript; charset=utf-8", APP_JS),
        "/style.css" => ("text/css; charset=utf-8", STYLE_CSS),
        _ => ("text/html; charset=utf-8", INDEX_HTML),
    }
}
