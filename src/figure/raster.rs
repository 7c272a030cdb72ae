//! SVG → PNG: the figure's SVG rendered by resvg with the embedded font as the only font, so a
//! PNG needs no system fonts, no fontconfig and nothing installed, and looks like the SVG
//! (anti-aliased lines, shaped text).

use std::sync::Arc;

use resvg::{tiny_skia, usvg};

use super::FigureError;
use super::draw::FAMILY;

/// DejaVu Sans (Bitstream Vera licence, DejaVu changes in the public domain; shipped with its
/// licence by the `dejavu` crate): Latin, Greek, super- and subscripts, combining dots, primes.
pub(super) fn font_data() -> &'static [u8] {
    dejavu::sans::regular()
}

/// The family name inside [`font_data`].
const FONT_NAME: &str = "DejaVu Sans";

/// Render `svg` (whose canvas is `size` units) at one pixel a unit and encode it as PNG.
pub(super) fn png(svg: &str, size: (u32, u32)) -> Result<Vec<u8>, FigureError> {
    let mut db = usvg::fontdb::Database::new();
    db.load_font_source(usvg::fontdb::Source::Binary(Arc::new(font_data())));
    db.set_sans_serif_family(FONT_NAME);
    let options = usvg::Options {
        font_family: FONT_NAME.into(),
        fontdb: Arc::new(db),
        ..Default::default()
    };
    debug_assert!(FAMILY.starts_with(FONT_NAME));
    let tree = usvg::Tree::from_str(svg, &options)
        .map_err(|e| FigureError(format!("cannot render the figure as PNG: {e}")))?;
    let (w, h) = size;
    let mut pixmap = tiny_skia::Pixmap::new(w, h)
        .ok_or_else(|| FigureError(format!("cannot make a {w}×{h} image")))?;
    let t = tree.size();
    let transform = tiny_skia::Transform::from_scale(
        w as f32 / t.width().max(1e-3),
        h as f32 / t.height().max(1e-3),
    );
    resvg::render(&tree, transform, &mut pixmap.as_mut());
    pixmap
        .encode_png()
        .map_err(|e| FigureError(format!("cannot encode the PNG: {e}")))
}
