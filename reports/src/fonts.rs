//! The plots' SVG parsed with the system's sans-serif font: what the PNG and PDF renditions
//! both draw from.

use std::sync::{Arc, OnceLock};

use resvg::usvg;

use crate::PlotError;

/// Sans-serif families tried in order for the plots' text; the first one installed is used.
const SANS_SERIF: [&str; 5] = [
    "DejaVu Sans",
    "Liberation Sans",
    "Noto Sans",
    "Helvetica",
    "Arial",
];

/// The system's fonts, loaded once, with `sans-serif` mapped to an installed family; `None`
/// when none of [`SANS_SERIF`] is installed.
fn fonts() -> Option<&'static Arc<usvg::fontdb::Database>> {
    static FONTS: OnceLock<Option<Arc<usvg::fontdb::Database>>> = OnceLock::new();
    FONTS
        .get_or_init(|| {
            let mut db = usvg::fontdb::Database::new();
            db.load_system_fonts();
            let family = SANS_SERIF.iter().find(|name| {
                db.faces()
                    .any(|f| f.families.iter().any(|(n, _)| n == *name))
            })?;
            db.set_sans_serif_family(*family);
            Some(Arc::new(db))
        })
        .as_ref()
}

/// `svg` parsed, its text shaped with the system's sans-serif font. Fails when no sans-serif
/// font is installed (the text would silently vanish): install `fonts-dejavu-core`.
pub(crate) fn svg_tree(svg: &str) -> Result<usvg::Tree, PlotError> {
    let fonts = fonts().ok_or_else(|| {
        PlotError(format!(
            "no sans-serif font for the plots' PNG and PDF (tried {}); install one, e.g. \
             Debian's fonts-dejavu-core",
            SANS_SERIF.join(", ")
        ))
    })?;
    let options = usvg::Options {
        fontdb: fonts.clone(),
        ..usvg::Options::default()
    };
    usvg::Tree::from_str(svg, &options).map_err(|e| PlotError(e.to_string()))
}
