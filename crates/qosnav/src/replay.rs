//! The replay page of a traced trial (docs/model.md §7, "The replay page"):
//! one HTML file with its script, style and data inline, so that it opens
//! from disk in any browser with no network and nothing else beside it.

use crate::mcap_log::AGV_COLOURS;
use crate::scene::Scene;
use serde::Serialize;

const TEMPLATE: &str = include_str!("replay.html");

/// The place in [`TEMPLATE`] that the scene's JSON fills.
const SLOT: &str = "__SCENE__";

#[derive(Serialize)]
struct PageData<'a> {
    #[serde(flatten)]
    scene: &'a Scene,
    colours: &'a [[u8; 3]],
}

/// The page of `scene`.
///
/// # Errors
/// The JSON encoder's, for a scene it cannot write (a non-finite number is
/// written as `null` instead, so in practice none).
pub fn page(scene: &Scene) -> Result<String, serde_json::Error> {
    let json = serde_json::to_string(&PageData {
        scene,
        colours: &AGV_COLOURS,
    })?;
    // Inside a <script> element only `</script` could end the data early;
    // escaping every `<` (valid JSON, the same string) rules it out whatever
    // the scenario's name holds.
    let json = json.replace('<', "\\u003c");
    Ok(TEMPLATE.replacen(SLOT, &json, 1))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_template_has_one_slot_and_no_external_resource() {
        assert_eq!(TEMPLATE.matches(SLOT).count(), 1);
        for outside in ["http:", "https:", "src=", "href=", "@import"] {
            assert!(!TEMPLATE.contains(outside), "{outside}");
        }
    }
}
