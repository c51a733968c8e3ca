//! The canvas: plotters primitives in final-pixel `f64` coordinates,
//! supersampled and box-filtered down; fonts, colours and text.

use super::Error;
use ab_glyph::{Font, FontRef, PxScale, ScaleFont, point};
use plotters::backend::BitMapBackend;
use plotters::coord::Shift;
use plotters::drawing::{DrawingArea, DrawingAreaErrorKind, IntoDrawingArea};
use plotters::element::{Circle, Polygon, Rectangle};
use plotters::style::{Color, RGBAColor, RGBColor};
use std::path::Path;
use std::sync::OnceLock;

/// Supersampling factor.
pub(super) const SS: u32 = 2;
/// DejaVu Sans cap height and descender as fractions of the pixel size
/// `ab_glyph` is given (ascent − descent = 1.164 em).
pub(super) const CAP: f64 = 0.626;
pub(super) const DESC: f64 = 0.203;

/// Okabe–Ito, reordered so the first colours are the most distinct on white;
/// yellow (hard to see) comes last.
pub(super) const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 114, 178),   // blue
    RGBColor(213, 94, 0),    // vermillion
    RGBColor(0, 158, 115),   // bluish green
    RGBColor(204, 121, 167), // reddish purple
    RGBColor(230, 159, 0),   // orange
    RGBColor(86, 180, 233),  // sky blue
    RGBColor(0, 0, 0),       // black
    RGBColor(240, 228, 66),  // yellow
];
pub(super) const INK: RGBColor = RGBColor(34, 34, 34);
pub(super) const GRID: RGBColor = RGBColor(225, 225, 225);
pub(super) const FRAME: RGBColor = RGBColor(60, 60, 60);
pub(super) const MUTED: RGBColor = RGBColor(120, 120, 120);
pub(super) const WHITE: RGBColor = RGBColor(255, 255, 255);
pub(super) const SAND: RGBColor = RGBColor(222, 190, 130);
pub(super) const SAND_EDGE: RGBColor = RGBColor(120, 80, 30);

/// Font scale: 1 at 720 × 540, never so small that ticks are unreadable.
pub(super) fn unit(width: u32, height: u32) -> f64 {
    (f64::from(width).min(f64::from(height) * 4.0 / 3.0) / 720.0).clamp(0.85, 4.0)
}

/// Horizontal text alignment.
#[derive(Clone, Copy)]
pub(super) enum HPos {
    Left,
    Center,
    Right,
}

pub(super) struct Fail(pub(super) String);

impl<E: std::error::Error + Send + Sync> From<DrawingAreaErrorKind<E>> for Fail {
    fn from(e: DrawingAreaErrorKind<E>) -> Self {
        Fail(e.to_string())
    }
}

pub(super) type Drawn = Result<(), Fail>;

pub(super) struct Fonts {
    pub(super) regular: FontRef<'static>,
    pub(super) bold: FontRef<'static>,
}

impl Fonts {
    pub(super) fn face(&self, bold: bool) -> &FontRef<'static> {
        if bold { &self.bold } else { &self.regular }
    }

    /// Advance width of `text` in supersampled pixels.
    pub(super) fn advance(&self, text: &str, size: f64, bold: bool) -> f32 {
        let font = self.face(bold).as_scaled(PxScale::from((size * f64::from(SS)) as f32));
        let mut w = 0.0;
        let mut prev = None;
        for ch in text.chars() {
            let id = font.glyph_id(ch);
            if let Some(p) = prev {
                w += font.kern(p, id);
            }
            w += font.h_advance(id);
            prev = Some(id);
        }
        w
    }

    /// Width of `text` in final pixels.
    pub(super) fn text_width(&self, text: &str, size: f64, bold: bool) -> f64 {
        f64::from(self.advance(text, size, bold)) / f64::from(SS)
    }
}

pub(super) fn fonts() -> Result<&'static Fonts, Fail> {
    static FONTS: OnceLock<Option<Fonts>> = OnceLock::new();
    FONTS
        .get_or_init(|| {
            Some(Fonts {
                regular: FontRef::try_from_slice(dejavu::sans::regular()).ok()?,
                bold: FontRef::try_from_slice(dejavu::sans::bold()).ok()?,
            })
        })
        .as_ref()
        .ok_or_else(|| Fail("cannot load the bundled DejaVu Sans font".into()))
}

/// Draw with `f` on a white canvas and write the PNG.
pub(super) fn render(path: &Path, width: u32, height: u32, f: impl FnOnce(&Canvas) -> Drawn) -> Result<(), Error> {
    let px = rasterize(path, width, height, f)?;
    write_png(path, width, height, &px)
}

/// Draw with `f` on a white canvas: the RGB pixels of the figure for `path`
/// (named in errors).
pub(super) fn rasterize(
    path: &Path,
    width: u32,
    height: u32,
    f: impl FnOnce(&Canvas) -> Drawn,
) -> Result<Vec<u8>, Error> {
    let fail = |msg: String| Error::Io { path: path.to_path_buf(), source: std::io::Error::other(msg) };
    if width == 0 || height == 0 {
        return Err(Error::Io {
            path: path.to_path_buf(),
            source: std::io::Error::new(std::io::ErrorKind::InvalidInput, "a figure needs a non-zero size"),
        });
    }
    let fonts = fonts().map_err(|Fail(m)| fail(m))?;
    let (w, h) = (width as usize, height as usize);
    let (hw, hh) = (w * SS as usize, h * SS as usize);
    let mut hi = vec![255u8; hw * hh * 3];
    {
        let area = BitMapBackend::with_buffer(&mut hi, (width * SS, height * SS)).into_drawing_area();
        let canvas = Canvas { area, fonts };
        f(&canvas).map_err(|Fail(m)| fail(m))?;
        canvas.area.present().map_err(|e| fail(e.to_string()))?;
    }
    let ss = SS as usize;
    let mut px = vec![0u8; w * h * 3];
    for y in 0..h {
        for x in 0..w {
            for ch in 0..3 {
                let mut sum = 0u32;
                for dy in 0..ss {
                    for dx in 0..ss {
                        sum += u32::from(hi[((y * ss + dy) * hw + x * ss + dx) * 3 + ch]);
                    }
                }
                px[(y * w + x) * 3 + ch] = ((sum + (ss * ss / 2) as u32) / (ss * ss) as u32) as u8;
            }
        }
    }
    Ok(px)
}

/// Write 8-bit RGB pixels as a PNG: flushed and synced, so a full disk is
/// an error here rather than a truncated image in a "complete" folder.
pub(crate) fn write_png(path: &Path, width: u32, height: u32, rgb: &[u8]) -> Result<(), Error> {
    let mut bytes = Vec::new();
    let to_io = |e: png::EncodingError| Error::Io { path: path.to_path_buf(), source: std::io::Error::other(e) };
    {
        let mut enc = png::Encoder::new(&mut bytes, width, height);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut wr = enc.write_header().map_err(to_io)?;
        wr.write_image_data(rgb).map_err(to_io)?;
        wr.finish().map_err(to_io)?;
    }
    crate::report::write_file(path, &bytes)
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Rect {
    pub(super) x0: f64,
    pub(super) y0: f64,
    pub(super) x1: f64,
    pub(super) y1: f64,
}

impl Rect {
    pub(super) fn w(&self) -> f64 {
        self.x1 - self.x0
    }
    pub(super) fn h(&self) -> f64 {
        self.y1 - self.y0
    }
    pub(super) fn contains(&self, (x, y): (f64, f64)) -> bool {
        x >= self.x0 && x <= self.x1 && y >= self.y0 && y <= self.y1
    }
    pub(super) fn intersects(&self, o: &Rect) -> bool {
        self.x0 < o.x1 && o.x0 < self.x1 && self.y0 < o.y1 && o.y0 < self.y1
    }
}

/// Where a text's `y` is: the top of its capitals, their middle, or the
/// bottom of its descenders.
#[derive(Clone, Copy)]
pub(super) enum VAlign {
    CapTop,
    Middle,
    Bottom,
}

pub(super) struct Canvas<'a> {
    pub(super) area: DrawingArea<BitMapBackend<'a>, Shift>,
    pub(super) fonts: &'static Fonts,
}

pub(super) fn hp(v: f64) -> i32 {
    (v * f64::from(SS)).round() as i32
}

impl Canvas<'_> {
    pub(super) fn face(&self, bold: bool) -> &FontRef<'static> {
        if bold { &self.fonts.bold } else { &self.fonts.regular }
    }

    /// Advance width of `text` in supersampled pixels.
    pub(super) fn advance(&self, text: &str, size: f64, bold: bool) -> f32 {
        self.fonts.advance(text, size, bold)
    }

    pub(super) fn text_width(&self, text: &str, size: f64, bold: bool) -> f64 {
        self.fonts.text_width(text, size, bold)
    }

    /// Horizontal text, or with `rotated` reading bottom to top (then `x` is
    /// the vertical alignment line and `y` the horizontal centre line).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn text(
        &self,
        text: &str,
        x: f64,
        y: f64,
        size: f64,
        h: HPos,
        v: VAlign,
        bold: bool,
        rotated: bool,
        color: RGBColor,
    ) -> Drawn {
        if text.is_empty() {
            return Ok(());
        }
        let ss = f64::from(SS);
        // The baseline's offset from the alignment line, along "down".
        let drop = match v {
            VAlign::CapTop => CAP * size,
            VAlign::Middle => CAP * size / 2.0,
            VAlign::Bottom => -DESC * size,
        };
        let (ax, ay) = if rotated { ((x + drop) * ss, y * ss) } else { (x * ss, (y + drop) * ss) };
        let face = self.face(bold);
        let scale = PxScale::from((size * ss) as f32);
        let font = face.as_scaled(scale);
        let width = self.advance(text, size, bold);
        let mut caret = match h {
            HPos::Left => 0.0,
            HPos::Center => -width / 2.0,
            HPos::Right => -width,
        };
        let mut pixels: Vec<(i32, i32, f32)> = vec![];
        let mut prev = None;
        for ch in text.chars() {
            let id = font.glyph_id(ch);
            if let Some(p) = prev {
                caret += font.kern(p, id);
            }
            // Glyph coordinates: x along the text, y down from the baseline.
            if let Some(outline) = face.outline_glyph(id.with_scale_and_position(scale, point(caret, 0.0))) {
                let b = outline.px_bounds();
                outline.draw(|gx, gy, cov| {
                    let (lx, ly) = (f64::from(b.min.x) + f64::from(gx), f64::from(b.min.y) + f64::from(gy));
                    let (sx, sy) = if rotated { (ax + ly, ay - lx - 1.0) } else { (ax + lx, ay + ly) };
                    pixels.push((sx.round() as i32, sy.round() as i32, cov));
                });
            }
            caret += font.h_advance(id);
            prev = Some(id);
        }
        for (px, py, cov) in pixels {
            if cov > 0.004 {
                self.area.draw_pixel((px, py), &color.mix(f64::from(cov.min(1.0))))?;
            }
        }
        Ok(())
    }

    pub(super) fn fill_rect(&self, r: Rect, color: RGBAColor) -> Drawn {
        self.area.draw(&Rectangle::new([(hp(r.x0), hp(r.y0)), (hp(r.x1), hp(r.y1))], color.filled()))?;
        Ok(())
    }

    /// A 1-pixel frame on pixel centres.
    pub(super) fn stroke_rect(&self, r: Rect, color: RGBColor) -> Drawn {
        let pts = [(r.x0, r.y0), (r.x1, r.y0), (r.x1, r.y1), (r.x0, r.y1), (r.x0, r.y0)];
        self.rule(&pts, color)
    }

    /// A crisp 1-pixel axis-aligned line (grid, frame, tick), its ends
    /// snapped to pixel centres.
    pub(super) fn rule(&self, pts: &[(f64, f64)], color: RGBColor) -> Drawn {
        let snap = |v: f64| (v - 0.5).round() + 0.5;
        let pts: Vec<(f64, f64)> = pts.iter().map(|&(x, y)| (snap(x), snap(y))).collect();
        self.polyline(&pts, color, 1.0)
    }

    /// An opaque polyline `width` pixels wide with round caps and joins,
    /// rasterised as one capsule per segment (plotters' wide paths are
    /// polygons that break up on short or zig-zag segments).
    pub(super) fn polyline(&self, pts: &[(f64, f64)], color: RGBColor, width: f64) -> Drawn {
        let ss = f64::from(SS);
        let r = (width * ss / 2.0).max(0.75);
        let (w, h) = self.area.dim_in_pixel();
        let (w, h) = (f64::from(w), f64::from(h));
        let mut last: Option<(f64, f64)> = None;
        for (i, &(x, y)) in pts.iter().enumerate() {
            let b = (x * ss, y * ss);
            let a = match last {
                Some(a) if (a.0 - b.0).hypot(a.1 - b.1) < 0.5 && i + 1 < pts.len() => continue,
                Some(a) => a,
                None if pts.len() == 1 => b,
                None => {
                    last = Some(b);
                    continue;
                }
            };
            let (dx, dy) = (b.0 - a.0, b.1 - a.1);
            let len2 = dx * dx + dy * dy;
            let x0 = (a.0.min(b.0) - r).floor().max(0.0);
            let x1 = (a.0.max(b.0) + r).ceil().min(w - 1.0);
            let y0 = (a.1.min(b.1) - r).floor().max(0.0);
            let y1 = (a.1.max(b.1) + r).ceil().min(h - 1.0);
            let mut py = y0;
            while py <= y1 {
                let mut px = x0;
                while px <= x1 {
                    let (cx, cy) = (px + 0.5 - a.0, py + 0.5 - a.1);
                    let t = if len2 > 0.0 { ((cx * dx + cy * dy) / len2).clamp(0.0, 1.0) } else { 0.0 };
                    let (ex, ey) = (cx - t * dx, cy - t * dy);
                    if ex * ex + ey * ey <= r * r {
                        self.area.draw_pixel((px as i32, py as i32), &color)?;
                    }
                    px += 1.0;
                }
                py += 1.0;
            }
            last = Some(b);
        }
        Ok(())
    }

    pub(super) fn polygon(&self, pts: &[(f64, f64)], color: RGBAColor) -> Drawn {
        if pts.len() >= 3 {
            let v: Vec<(i32, i32)> = pts.iter().map(|&(x, y)| (hp(x), hp(y))).collect();
            self.area.draw(&Polygon::new(v, color.filled()))?;
        }
        Ok(())
    }

    /// Marker `kind` (circle, square, triangle, diamond, inverted triangle)
    /// of radius `r` at `(x, y)`, white-edged so overlapping markers stay
    /// distinguishable.
    pub(super) fn marker(&self, kind: usize, x: f64, y: f64, r: f64, color: RGBColor) -> Drawn {
        let shape = |r: f64| -> Vec<(f64, f64)> {
            match kind % 5 {
                1 => vec![(x - r, y - r), (x + r, y - r), (x + r, y + r), (x - r, y + r)],
                2 => vec![(x, y - 1.2 * r), (x + 1.1 * r, y + 0.8 * r), (x - 1.1 * r, y + 0.8 * r)],
                3 => vec![(x, y - 1.3 * r), (x + 1.3 * r, y), (x, y + 1.3 * r), (x - 1.3 * r, y)],
                _ => vec![(x, y + 1.2 * r), (x + 1.1 * r, y - 0.8 * r), (x - 1.1 * r, y - 0.8 * r)],
            }
        };
        let edge = 0.9;
        if kind.is_multiple_of(5) {
            self.area.draw(&Circle::new((hp(x), hp(y)), hp(r + edge), WHITE.filled()))?;
            self.area.draw(&Circle::new((hp(x), hp(y)), hp(r), color.filled()))?;
        } else {
            self.polygon(&shape(r + edge * 1.4), WHITE.to_rgba())?;
            self.polygon(&shape(r), color.to_rgba())?;
        }
        Ok(())
    }
}
