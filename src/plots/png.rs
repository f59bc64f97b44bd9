//! The PNG backend of the figures: plotters' bitmap backend with its own text setting.

use super::FONT;
use plotters::prelude::{BitMapBackend, DrawingBackend};
use plotters::style::text_anchor::{HPos, VPos};
use plotters_backend::{BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingErrorKind};

/// The bitmap backend with its text set by ab_glyph at sub-pixel positions on one baseline.
/// plotters 0.3.7 rounds each glyph's vertical offset and advance on its own, which lifts a
/// decimal point above the digits' baseline and spaces "0. 41"; the boxes it lays text out
/// in are kept, so that labels sit where plotters expects them.
pub(super) struct Png<'a>(pub(super) BitMapBackend<'a>);

type PngError<'a> = DrawingErrorKind<<BitMapBackend<'a> as DrawingBackend>::ErrorType>;

impl<'a> DrawingBackend for Png<'a> {
    type ErrorType = <BitMapBackend<'a> as DrawingBackend>::ErrorType;
    fn get_size(&self) -> (u32, u32) {
        self.0.get_size()
    }
    fn ensure_prepared(&mut self) -> Result<(), PngError<'a>> {
        self.0.ensure_prepared()
    }
    fn present(&mut self) -> Result<(), PngError<'a>> {
        self.0.present()
    }
    fn draw_pixel(&mut self, point: BackendCoord, colour: BackendColor) -> Result<(), PngError<'a>> {
        self.0.draw_pixel(point, colour)
    }
    fn draw_line<S: BackendStyle>(&mut self, from: BackendCoord, to: BackendCoord, style: &S) -> Result<(), PngError<'a>> {
        self.0.draw_line(from, to, style)
    }
    fn draw_rect<S: BackendStyle>(&mut self, a: BackendCoord, b: BackendCoord, style: &S, fill: bool) -> Result<(), PngError<'a>> {
        self.0.draw_rect(a, b, style, fill)
    }
    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(&mut self, path: I, style: &S) -> Result<(), PngError<'a>> {
        self.0.draw_path(path, style)
    }
    fn draw_circle<S: BackendStyle>(&mut self, centre: BackendCoord, radius: u32, style: &S, fill: bool) -> Result<(), PngError<'a>> {
        self.0.draw_circle(centre, radius, style, fill)
    }
    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(&mut self, vertices: I, style: &S) -> Result<(), PngError<'a>> {
        self.0.fill_polygon(vertices, style)
    }
    fn blit_bitmap(&mut self, pos: BackendCoord, size: (u32, u32), src: &[u8]) -> Result<(), PngError<'a>> {
        self.0.blit_bitmap(pos, size, src)
    }
    fn draw_text<T: BackendTextStyle>(&mut self, text: &str, style: &T, pos: BackendCoord) -> Result<(), PngError<'a>> {
        use ab_glyph::{Font, ScaleFont};
        let colour = style.color();
        if colour.alpha == 0.0 {
            return Ok(());
        }
        let ((min_x, min_y), (max_x, max_y)) = style.layout_box(text).map_err(|e| DrawingErrorKind::FontError(Box::new(e)))?;
        let dx = match style.anchor().h_pos {
            HPos::Left => 0,
            HPos::Right => min_x - max_x,
            HPos::Center => (min_x - max_x) / 2,
        };
        let dy = match style.anchor().v_pos {
            VPos::Top => 0,
            VPos::Center => (min_y - max_y) / 2,
            VPos::Bottom => min_y - max_y,
        };
        let font = ab_glyph::FontRef::try_from_slice(FONT).map_err(|e| DrawingErrorKind::FontError(Box::new(e)))?;
        let font = font.as_scaled(style.size() as f32);
        // plotters puts the baseline half a size below the top of the box.
        let baseline = style.size() as f32 / 2.0;
        let (transform, (width, height)) = (style.transform(), self.get_size());
        let (mut x, mut previous) = (0f32, None);
        let mut pixels = Vec::new();
        for c in text.chars() {
            let id = font.glyph_id(c);
            if let Some(p) = previous {
                x += font.kern(p, id);
            }
            if let Some(outline) = font.outline_glyph(id.with_scale_and_position(font.scale(), ab_glyph::point(x, baseline))) {
                let bounds = outline.px_bounds();
                outline.draw(|gx, gy, coverage| pixels.push((bounds.min.x as i32 + gx as i32, bounds.min.y as i32 + gy as i32, coverage)));
            }
            x += font.h_advance(id);
            previous = Some(id);
        }
        for (px, py, coverage) in pixels {
            let (tx, ty) = transform.transform(px + dx - min_x, py + dy - min_y);
            let (tx, ty) = (pos.0 + tx, pos.1 + ty);
            if tx >= 0 && ty >= 0 && (tx as u32) < width && (ty as u32) < height {
                self.0.draw_pixel((tx, ty), BackendColor { alpha: colour.alpha * coverage as f64, rgb: colour.rgb })?;
            }
        }
        Ok(())
    }
}
