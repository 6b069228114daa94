//! The page: `assets/view/view.html` filled with its style, the view's data as JSON, its script,
//! and three.js, all embedded so that it opens from a file with no network.
//!
//! three.js comes as ES modules; an import map names each one as a `data:` URL (base64), so
//! that `import ... from 'three'` in the page's script and in the orbit control resolves with
//! no server. `three.module.min.js` imports its core by the relative path
//! `./three.core.min.js`, which cannot be resolved against a `data:` URL: that one specifier
//! is renamed `three/core`, the import map's name for the core.

use base64::Engine as _;
use base64::engine::general_purpose::STANDARD;

use super::data::View;

/// The page, with `{{name}}` where each part goes.
const TEMPLATE: &str = include_str!("../../assets/view/view.html");
/// Its style sheet.
const STYLE: &str = include_str!("../../assets/view/view.css");
/// Its script: an ES module importing `three` and the orbit control.
const SCRIPT: &str = include_str!("../../assets/view/view.js");
/// three.js's renderers, importing its core.
const THREE: &str = include_str!("../../assets/view/three/three.module.min.js");
/// three.js's core.
const THREE_CORE: &str = include_str!("../../assets/view/three/three.core.min.js");
/// three.js's orbit control (mouse: orbit, zoom, pan).
const ORBIT: &str = include_str!("../../assets/view/three/OrbitControls.js");

/// How `three.module.min.js` imports its core, and the name it is given instead.
const CORE_IMPORT: (&str, &str) = ("from\"./three.core.min.js\"", "from\"three/core\"");

/// The whole page for `view`.
pub fn html(view: &View) -> String {
    // `<` is escaped in the JSON so that no text of a script (a statement, a name) can end
    // the element it is in.
    let data = serde_json::to_string(view)
        .unwrap_or_else(|_| "null".to_string())
        .replace('<', "\\u003c");
    fill(
        TEMPLATE,
        &[
            ("title", &escape(&format!("{}: arm view", view.title))),
            ("style", STYLE),
            ("importmap", &import_map()),
            ("data", &data),
            ("script", SCRIPT),
        ],
    )
}

/// The import map: each module as a `data:` URL.
fn import_map() -> String {
    let (relative, named) = CORE_IMPORT;
    let three = THREE.replace(relative, named);
    let url = |code: &str| format!("data:text/javascript;base64,{}", STANDARD.encode(code));
    serde_json::json!({
        "imports": {
            "three": url(&three),
            "three/core": url(THREE_CORE),
            "three/addons/controls/OrbitControls.js": url(ORBIT),
        }
    })
    .to_string()
}

/// `template` with every `{{name}}` replaced by its part, in one pass over the template (a
/// part's own text is never searched for names).
fn fill(template: &str, parts: &[(&str, &str)]) -> String {
    let size = template.len() + parts.iter().map(|(_, p)| p.len()).sum::<usize>();
    let mut out = String::with_capacity(size);
    let mut rest = template;
    while let Some(open) = rest.find("{{") {
        out.push_str(&rest[..open]);
        let after = &rest[open + 2..];
        let part = (after.find("}}"))
            .and_then(|close| parts.iter().find(|(name, _)| *name == &after[..close]));
        if let Some((name, text)) = part {
            out.push_str(text);
            rest = &after[name.len() + 2..];
        } else {
            out.push_str("{{");
            rest = after;
        }
    }
    out.push_str(rest);
    out
}

/// Text for HTML: `&`, `<`, `>` and `"` escaped.
fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_core_import_is_renamed_once_per_use() {
        let (relative, named) = CORE_IMPORT;
        // One import and one re-export of the core: both renamed, none left.
        assert_eq!(THREE.matches(relative).count(), 2);
        let renamed = THREE.replace(relative, named);
        assert!(!renamed.contains("./three.core.min.js"));
        // No other relative import is left that a `data:` URL could not resolve.
        assert!(!renamed.contains("from\"./") && !ORBIT.contains("from './"));
    }

    #[test]
    fn embedded_scripts_cannot_end_their_element() {
        for (name, text) in [("view.js", SCRIPT), ("view.css", STYLE)] {
            assert!(!text.to_lowercase().contains("</script"), "{name}");
            assert!(!text.to_lowercase().contains("</style"), "{name}");
        }
    }

    #[test]
    fn every_part_is_filled_once_and_parts_are_not_searched() {
        let filled = fill(
            "<title>{{title}}</title>{{data}}{{ nothing }}",
            &[("title", "a {{data}} b"), ("data", "[1]")],
        );
        assert_eq!(filled, "<title>a {{data}} b</title>[1]{{ nothing }}");
        for name in ["title", "style", "importmap", "data", "script"] {
            let marker = format!("{{{{{name}}}}}");
            assert_eq!(TEMPLATE.matches(&marker).count(), 1, "{name}");
        }
        assert_eq!(escape("<b> & \"c\""), "&lt;b&gt; &amp; &quot;c&quot;");
    }
}
