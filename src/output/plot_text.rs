//! Text in PNG figures, drawn glyph by glyph at the positions the font gives.
//!
//! `plotters` 0.3.7 rasterises text for its bitmap backend (`style/font/ab_glyph.rs`) with
//! two slips that make letters dance: each glyph's outline is drawn from its pen position
//! without the glyph's left side bearing (`px_bounds().min.x` is never added), and the pen
//! position is truncated to whole pixels per glyph. A "1" (wide bearing) then sits too far
//! left of the "0" after it, so "10 km" reads "1 0 km" and "obstacle" reads "obstac le".
//! [`GlyphText`] wraps a backend and draws text itself with `ab_glyph` (the crate plotters
//! uses, so no new font code): each glyph placed at its pen position (kept in fractions of a
//! pixel) plus its bearing, kerning included. Every other call goes to the wrapped backend.
//! The SVG backend writes `<text>` elements that the viewer lays out, so it needs no wrapper.

use ab_glyph::{Font, FontRef, PxScale, ScaleFont, point};
use plotters::prelude::DrawingBackend;
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingErrorKind, FontStyle,
    text_anchor::{HPos, VPos},
};

/// The baseline's depth below the top of a line of text, in ems. `plotters` gives a line
/// the height size / 1.24 (0.81 em); a baseline at 0.74 em puts DejaVu's capitals (0.73 em
/// tall) inside that box, so that a title, a tick label or a centred label sits where its
/// box says.
const BASELINE_EM: f32 = 0.74;

/// A backend whose text is drawn by [`layout`] instead of by `plotters`' rasteriser.
pub(crate) struct GlyphText<B> {
    inner: B,
    regular: FontRef<'static>,
    bold: FontRef<'static>,
}

impl<B> GlyphText<B> {
    /// Wraps `inner`, drawing its text in the embedded DejaVu Sans.
    pub(crate) fn new(inner: B) -> Result<Self, String> {
        let font = |bytes: &'static [u8]| {
            FontRef::try_from_slice(bytes).map_err(|_| "the embedded font is invalid".to_string())
        };
        Ok(GlyphText {
            inner,
            regular: font(dejavu::sans::regular())?,
            bold: font(dejavu::sans::bold())?,
        })
    }

    fn font(&self, style: FontStyle) -> &FontRef<'static> {
        match style {
            FontStyle::Bold => &self.bold,
            _ => &self.regular,
        }
    }
}

/// One glyph of a laid-out line: its id and the x of its pen position, in pixels from the
/// line's start.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Placed {
    pub(crate) glyph: ab_glyph::GlyphId,
    pub(crate) pen_x: f32,
}

/// The glyphs of `text` at `size` pixels per em with their pen positions (advances and
/// kerning summed in fractions of a pixel), and the line's width.
pub(crate) fn layout(font: &FontRef<'_>, size: f32, text: &str) -> (Vec<Placed>, f32) {
    let scaled = font.as_scaled(PxScale::from(size));
    let mut pen = 0.0f32;
    let mut previous = None;
    let mut placed = Vec::with_capacity(text.len());
    for c in text.chars() {
        let glyph = scaled.glyph_id(c);
        if let Some(p) = previous {
            pen += scaled.kern(p, glyph);
        }
        placed.push(Placed { glyph, pen_x: pen });
        pen += scaled.h_advance(glyph);
        previous = Some(glyph);
    }
    (placed, pen)
}

/// The width in pixels of `text` at `size` pixels per em in the embedded regular font.
pub(crate) fn text_width(size: f32, text: &str) -> f32 {
    static FONT: std::sync::OnceLock<Option<FontRef<'static>>> = std::sync::OnceLock::new();
    FONT.get_or_init(|| FontRef::try_from_slice(dejavu::sans::regular()).ok())
        .as_ref()
        // Without a font (never: it is embedded), an em per character overestimates.
        .map_or(size * text.chars().count() as f32, |f| {
            layout(f, size, text).1
        })
}

/// The line box `plotters` lays text out in: (width, height) in pixels.
fn line_box(font: &FontRef<'_>, size: f64, text: &str) -> (i32, i32) {
    let (_, width) = layout(font, size as f32, text);
    (width.round() as i32, (size / 1.24) as i32)
}

impl<B: DrawingBackend> DrawingBackend for GlyphText<B> {
    type ErrorType = B::ErrorType;

    fn get_size(&self) -> (u32, u32) {
        self.inner.get_size()
    }

    fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.ensure_prepared()
    }

    fn present(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.present()
    }

    fn draw_pixel(
        &mut self,
        point: BackendCoord,
        color: BackendColor,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_pixel(point, color)
    }

    fn draw_line<S: BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_line(from, to, style)
    }

    fn draw_rect<S: BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_rect(upper_left, bottom_right, style, fill)
    }

    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_path(path, style)
    }

    fn draw_circle<S: BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_circle(center, radius, style, fill)
    }

    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.fill_polygon(vert, style)
    }

    fn blit_bitmap(
        &mut self,
        pos: BackendCoord,
        size: (u32, u32),
        src: &[u8],
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.blit_bitmap(pos, size, src)
    }

    fn estimate_text_size<S: BackendTextStyle>(
        &self,
        text: &str,
        style: &S,
    ) -> Result<(u32, u32), DrawingErrorKind<Self::ErrorType>> {
        let (w, h) = line_box(self.font(style.style()), style.size(), text);
        Ok((w.max(0) as u32, h.max(0) as u32))
    }

    fn draw_text<S: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &S,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        let colour = style.color();
        if colour.alpha == 0.0 {
            return Ok(());
        }
        let font = self.font(style.style()).clone();
        let size = style.size() as f32;
        let (width, height) = line_box(&font, style.size(), text);
        // The anchor as plotters places it: the line box's corner, edge middle or centre.
        let dx = match style.anchor().h_pos {
            HPos::Left => 0,
            HPos::Right => -width,
            HPos::Center => -width / 2,
        };
        let dy = match style.anchor().v_pos {
            VPos::Top => 0,
            VPos::Center => -height / 2,
            VPos::Bottom => -height,
        };
        let transform = style.transform();
        let (w, h) = self.get_size();
        let scaled = font.as_scaled(PxScale::from(size));
        let baseline = BASELINE_EM * size;
        let (placed, _) = layout(&font, size, text);
        let mut pixels: Vec<(i32, i32, f32)> = Vec::new();
        for p in placed {
            let glyph = p
                .glyph
                .with_scale_and_position(scaled.scale(), point(p.pen_x, baseline));
            let Some(outline) = scaled.outline_glyph(glyph) else {
                continue;
            };
            let bounds = outline.px_bounds();
            let (bx, by) = (bounds.min.x as i32, bounds.min.y as i32);
            outline.draw(|x, y, coverage| {
                pixels.push((bx + x as i32, by + y as i32, coverage));
            });
        }
        for (x, y, coverage) in pixels {
            if coverage <= 0.0 {
                continue;
            }
            // Rotated text (a y-axis label) turns about the anchor, as in plotters.
            let (x, y) = transform.transform(x + dx, y + dy);
            let (x, y) = (pos.0 + x, pos.1 + y);
            if x >= 0 && y >= 0 && (x as u32) < w && (y as u32) < h {
                self.inner
                    .draw_pixel((x, y), colour.mix(f64::from(coverage.min(1.0))))?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use plotters::prelude::*;

    /// Columns holding ink (dark pixels) in a white RGB buffer of width `w`.
    fn ink_columns(rgb: &[u8], w: usize) -> Vec<usize> {
        let mut columns: Vec<usize> = rgb
            .chunks_exact(3)
            .enumerate()
            .filter(|(_, p)| p.iter().all(|&c| c < 128))
            .map(|(k, _)| k % w)
            .collect();
        columns.sort_unstable();
        columns.dedup();
        columns
    }

    /// Draws `text` at x = 10 in a 200 × 60 picture and returns the ink's columns.
    fn render(text: &str) -> Vec<usize> {
        let (w, h) = (200u32, 60u32);
        let mut rgb = vec![255u8; (w * h * 3) as usize];
        {
            let backend = GlyphText::new(BitMapBackend::with_buffer(&mut rgb, (w, h))).unwrap();
            let root = backend.into_drawing_area();
            let style = ("sans-serif", 40).into_font().color(&BLACK);
            root.draw(&Text::new(text.to_string(), (10, 10), style))
                .unwrap();
            root.present().unwrap();
        }
        ink_columns(&rgb, w as usize)
    }

    /// Issue #20: the ink of each glyph starts at its pen position plus its left side
    /// bearing (read from the font's metrics table, not from the outline), so "10" has
    /// the "1" and the "0" where the font puts them; plotters' own rasteriser drew both
    /// glyphs a bearing too far left (4 px for this "1").
    #[test]
    fn glyphs_start_at_pen_plus_bearing() {
        let font = FontRef::try_from_slice(dejavu::sans::regular()).unwrap();
        let scaled = font.as_scaled(PxScale::from(40.0));
        let one = scaled.glyph_id('1');
        let zero = scaled.glyph_id('0');
        let lsb_one = scaled.h_side_bearing(one);
        let lsb_zero = scaled.h_side_bearing(zero);
        assert!(lsb_one > 3.0, "the test needs a visible bearing: {lsb_one}");

        let alone = render("1");
        let first = *alone.first().expect("ink") as f32;
        assert!(
            (first - (10.0 + lsb_one)).abs() <= 1.0,
            "'1' ink at {first}, pen 10 + bearing {lsb_one}"
        );

        // In "10" the "0"'s ink starts after the "1"'s advance plus its own bearing: the
        // first ink column right of the gap after the "1".
        let both = render("10");
        let one_end = alone.last().copied().unwrap();
        let zero_start = *both.iter().find(|&&c| c > one_end + 1).expect("a gap") as f32;
        let expected = 10.0 + scaled.h_advance(one) + scaled.kern(one, zero) + lsb_zero;
        assert!(
            (zero_start - expected).abs() <= 1.0,
            "'0' ink at {zero_start}, expected {expected}"
        );
    }

    #[test]
    fn the_line_box_is_the_sum_of_advances() {
        let font = FontRef::try_from_slice(dejavu::sans::regular()).unwrap();
        let (placed, width) = layout(&font, 20.0, "ab");
        assert_eq!(placed.len(), 2);
        assert!(placed[0].pen_x.abs() < 1e-6);
        let scaled = font.as_scaled(PxScale::from(20.0));
        let a = scaled.h_advance(scaled.glyph_id('a'));
        assert!((placed[1].pen_x - a).abs() < 0.5);
        assert!(width > a);
    }
}
