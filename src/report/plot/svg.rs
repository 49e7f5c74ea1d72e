//! A small SVG drawing backend for plotters that tags what it draws.
//!
//! plotters lays out the charts (axes, ticks, labels, coordinate mapping); this backend turns
//! its drawing calls into SVG elements. Compared with plotters' own `SVGBackend` it adds what
//! the pictures need and that backend cannot express:
//!
//! - a **tag** (a `class` attribute and an optional `stroke-dasharray`) set by the caller
//!   before each series is drawn, so that a dashed series is one `<polyline>`, not one element
//!   per dash, and so that tests and readers can find every series by its class;
//! - **text** as plain `<text>` elements whose font the viewer supplies (no font file, no
//!   system font library at build or run time), with a width estimate from average
//!   sans-serif glyph widths that plotters uses to lay out tick labels and axis titles.
//!
//! Output is a pure function of the drawing calls: integer pixel coordinates and fixed
//! number formats, so the same input gives the same bytes.

use std::cell::RefCell;
use std::fmt::Write as _;
use std::rc::Rc;

use plotters_backend::text_anchor::{HPos, VPos};
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingBackend, DrawingErrorKind,
    FontStyle, FontTransform,
};

/// What the next drawing calls belong to.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Tag {
    /// The `class` attribute (space-separated tokens).
    pub class: String,
    /// A `stroke-dasharray` for lines and paths, e.g. `"8 4"`; `None` draws solid.
    pub dash: Option<&'static str>,
}

impl Tag {
    /// A solid tag.
    pub fn solid(class: impl Into<String>) -> Self {
        Tag {
            class: class.into(),
            dash: None,
        }
    }

    /// A tag with a dash pattern.
    pub fn dashed(class: impl Into<String>, dash: Option<&'static str>) -> Self {
        Tag {
            class: class.into(),
            dash,
        }
    }
}

/// The document being drawn: the SVG body and the current tag.
#[derive(Debug, Default)]
struct Doc {
    body: String,
    tag: Option<Tag>,
}

/// The caller's handle on a document: sets tags between drawing calls and takes the
/// finished SVG.
#[derive(Debug, Clone)]
pub(crate) struct SvgDoc {
    doc: Rc<RefCell<Doc>>,
    size: (u32, u32),
}

impl SvgDoc {
    /// A blank document of `width` x `height` pixels and the backend that draws into it.
    pub fn new(width: u32, height: u32) -> (SvgDoc, TaggedSvg) {
        let doc = Rc::new(RefCell::new(Doc::default()));
        let handle = SvgDoc {
            doc: Rc::clone(&doc),
            size: (width, height),
        };
        (
            handle,
            TaggedSvg {
                doc,
                size: (width, height),
            },
        )
    }

    /// Sets the tag of the following drawing calls (`None`: untagged).
    pub fn set_tag(&self, tag: Option<Tag>) {
        self.doc.borrow_mut().tag = tag;
    }

    /// Runs `f` with `tag` set, then clears the tag.
    pub fn tagged<T>(&self, tag: Tag, f: impl FnOnce() -> T) -> T {
        self.set_tag(Some(tag));
        let out = f();
        self.set_tag(None);
        out
    }

    /// The finished SVG document with a `<title>`; call after every drawing area is dropped.
    pub fn finish(&self, title: &str) -> String {
        let (w, h) = self.size;
        let doc = self.doc.borrow();
        let mut out = String::with_capacity(doc.body.len() + 512);
        out.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
        let _ = writeln!(
            out,
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" \
             viewBox=\"0 0 {w} {h}\" font-family=\"{FONT_FAMILY}\">"
        );
        out.push_str("<title>");
        escape_into(&mut out, title);
        out.push_str("</title>\n");
        out.push_str(&doc.body);
        out.push_str("</svg>\n");
        out
    }
}

/// The font family written into the SVG: the viewer's default sans-serif face.
pub(crate) const FONT_FAMILY: &str = "DejaVu Sans, Verdana, Arial, Helvetica, sans-serif";

/// The plotters backend writing into an [`SvgDoc`].
#[derive(Debug)]
pub(crate) struct TaggedSvg {
    doc: Rc<RefCell<Doc>>,
    size: (u32, u32),
}

/// Escapes text for an XML attribute or text node.
fn escape_into(out: &mut String, s: &str) {
    for c in s.chars() {
        match c {
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '&' => out.push_str("&amp;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            // Control characters are not allowed in XML 1.0 text.
            c if (c as u32) < 0x20 && c != '\t' && c != '\n' => out.push(' '),
            c => out.push(c),
        }
    }
}

fn color_hex(c: BackendColor) -> String {
    let (r, g, b) = c.rgb;
    format!("#{r:02x}{g:02x}{b:02x}")
}

/// Opacity with at most three decimals (deterministic, short).
fn opacity(a: f64) -> String {
    let v = (a.clamp(0.0, 1.0) * 1000.0).round() / 1000.0;
    format!("{v}")
}

impl TaggedSvg {
    /// Writes the opening of an element with the current tag's class.
    fn open(&self, out: &mut String, name: &str, tag: Option<&Tag>) {
        out.push('<');
        out.push_str(name);
        if let Some(t) = tag {
            out.push_str(" class=\"");
            escape_into(out, &t.class);
            out.push('"');
        }
    }

    fn stroke_attrs(out: &mut String, style: &impl BackendStyle, tag: Option<&Tag>) {
        let c = style.color();
        let _ = write!(
            out,
            " fill=\"none\" stroke=\"{}\" stroke-width=\"{}\"",
            color_hex(c),
            style.stroke_width().max(1)
        );
        if c.alpha < 1.0 {
            let _ = write!(out, " stroke-opacity=\"{}\"", opacity(c.alpha));
        }
        if let Some(d) = tag.and_then(|t| t.dash) {
            let _ = write!(
                out,
                " stroke-dasharray=\"{d}\" stroke-linecap=\"butt\" stroke-linejoin=\"round\""
            );
        } else {
            out.push_str(" stroke-linecap=\"round\" stroke-linejoin=\"round\"");
        }
    }

    fn fill_attrs(out: &mut String, c: BackendColor) {
        let _ = write!(out, " fill=\"{}\" stroke=\"none\"", color_hex(c));
        if c.alpha < 1.0 {
            let _ = write!(out, " fill-opacity=\"{}\"", opacity(c.alpha));
        }
    }

    fn points(out: &mut String, pts: &[BackendCoord]) {
        out.push_str(" points=\"");
        for (i, (x, y)) in pts.iter().enumerate() {
            if i > 0 {
                out.push(' ');
            }
            let _ = write!(out, "{x},{y}");
        }
        out.push('"');
    }
}

/// Average advance widths of a sans-serif face (DejaVu Sans / Verdana class), in em.
///
/// Only used to lay out text (plotters asks how wide a tick label or axis title is); the
/// viewer draws the glyphs. Slightly generous so that labels never collide.
pub(crate) fn char_width_em(c: char) -> f64 {
    match c {
        ' ' => 0.32,
        'i' | 'j' | 'l' | '.' | ',' | ':' | ';' | '\'' | '|' | '!' => 0.30,
        'f' | 't' | 'r' | 'I' | '(' | ')' | '[' | ']' | '/' | '-' => 0.40,
        'm' | 'w' => 0.95,
        'M' | 'W' => 0.95,
        'A'..='Z' => 0.72,
        '0'..='9' => 0.64,
        'a'..='z' => 0.61,
        '=' | '+' | '<' | '>' | '~' | '^' => 0.84,
        '%' => 1.0,
        '\u{00b0}' => 0.5,
        _ => 0.7,
    }
}

/// Estimated width in pixels of `text` at `size` pixels.
pub(crate) fn text_width_px(text: &str, size: f64) -> f64 {
    text.chars().map(char_width_em).sum::<f64>() * size
}

impl DrawingBackend for TaggedSvg {
    type ErrorType = std::fmt::Error;

    fn get_size(&self) -> (u32, u32) {
        self.size
    }

    fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        Ok(())
    }

    fn present(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        Ok(())
    }

    fn draw_pixel(
        &mut self,
        point: BackendCoord,
        color: BackendColor,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        if color.alpha == 0.0 {
            return Ok(());
        }
        let mut d = self.doc.borrow_mut();
        let Doc { body, tag } = &mut *d;
        self.open(body, "rect", tag.as_ref());
        let _ = write!(
            body,
            " x=\"{}\" y=\"{}\" width=\"1\" height=\"1\"",
            point.0, point.1
        );
        Self::fill_attrs(body, color);
        body.push_str("/>\n");
        Ok(())
    }

    fn draw_line<S: BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        if style.color().alpha == 0.0 {
            return Ok(());
        }
        let mut d = self.doc.borrow_mut();
        let Doc { body, tag } = &mut *d;
        self.open(body, "line", tag.as_ref());
        let _ = write!(
            body,
            " x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\"",
            from.0, from.1, to.0, to.1
        );
        Self::stroke_attrs(body, style, tag.as_ref());
        body.push_str("/>\n");
        Ok(())
    }

    fn draw_rect<S: BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        if style.color().alpha == 0.0 {
            return Ok(());
        }
        let mut d = self.doc.borrow_mut();
        let Doc { body, tag } = &mut *d;
        self.open(body, "rect", tag.as_ref());
        let (x0, x1) = (
            upper_left.0.min(bottom_right.0),
            upper_left.0.max(bottom_right.0),
        );
        let (y0, y1) = (
            upper_left.1.min(bottom_right.1),
            upper_left.1.max(bottom_right.1),
        );
        let _ = write!(
            body,
            " x=\"{x0}\" y=\"{y0}\" width=\"{}\" height=\"{}\"",
            x1 - x0,
            y1 - y0
        );
        if fill {
            Self::fill_attrs(body, style.color());
        } else {
            Self::stroke_attrs(body, style, tag.as_ref());
        }
        body.push_str("/>\n");
        Ok(())
    }

    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        if style.color().alpha == 0.0 {
            return Ok(());
        }
        let mut pts: Vec<BackendCoord> = Vec::new();
        for p in path {
            // Consecutive duplicates (several data points on one pixel) add nothing.
            if pts.last() != Some(&p) {
                pts.push(p);
            }
        }
        if pts.len() == 1 {
            pts.push(pts[0]);
        }
        if pts.is_empty() {
            return Ok(());
        }
        let mut d = self.doc.borrow_mut();
        let Doc { body, tag } = &mut *d;
        self.open(body, "polyline", tag.as_ref());
        Self::stroke_attrs(body, style, tag.as_ref());
        Self::points(body, &pts);
        body.push_str("/>\n");
        Ok(())
    }

    fn draw_circle<S: BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        if style.color().alpha == 0.0 {
            return Ok(());
        }
        let mut d = self.doc.borrow_mut();
        let Doc { body, tag } = &mut *d;
        self.open(body, "circle", tag.as_ref());
        let _ = write!(
            body,
            " cx=\"{}\" cy=\"{}\" r=\"{radius}\"",
            center.0, center.1
        );
        if fill {
            Self::fill_attrs(body, style.color());
        } else {
            Self::stroke_attrs(body, style, tag.as_ref());
        }
        body.push_str("/>\n");
        Ok(())
    }

    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        if style.color().alpha == 0.0 {
            return Ok(());
        }
        let pts: Vec<BackendCoord> = vert.into_iter().collect();
        if pts.is_empty() {
            return Ok(());
        }
        let mut d = self.doc.borrow_mut();
        let Doc { body, tag } = &mut *d;
        self.open(body, "polygon", tag.as_ref());
        Self::fill_attrs(body, style.color());
        Self::points(body, &pts);
        body.push_str("/>\n");
        Ok(())
    }

    fn draw_text<TStyle: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &TStyle,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        let color = style.color();
        if color.alpha == 0.0 || text.is_empty() {
            return Ok(());
        }
        let anchor = match style.anchor().h_pos {
            HPos::Left => "start",
            HPos::Center => "middle",
            HPos::Right => "end",
        };
        let size = style.size();
        // plotters gives the anchor point; shift the baseline so that the text's top, middle
        // or bottom sits there (ascent ~0.76 em, descent ~0.24 em).
        let dy = match style.anchor().v_pos {
            VPos::Top => 0.76 * size,
            VPos::Center => 0.5 * 0.76 * size - 0.5 * 0.24 * size,
            VPos::Bottom => -0.24 * size,
        };
        let rotation = match style.transform() {
            FontTransform::Rotate90 => Some(90),
            FontTransform::Rotate180 => Some(180),
            FontTransform::Rotate270 => Some(270),
            _ => None,
        };
        let mut d = self.doc.borrow_mut();
        let Doc { body, tag } = &mut *d;
        self.open(body, "text", tag.as_ref());
        let _ = write!(
            body,
            " x=\"{}\" y=\"{}\" dy=\"{}\" font-size=\"{}\" text-anchor=\"{anchor}\" fill=\"{}\"",
            pos.0,
            pos.1,
            (dy * 10.0).round() / 10.0,
            (size * 10.0).round() / 10.0,
            color_hex(color)
        );
        if color.alpha < 1.0 {
            let _ = write!(body, " fill-opacity=\"{}\"", opacity(color.alpha));
        }
        match style.style() {
            FontStyle::Bold => body.push_str(" font-weight=\"bold\""),
            FontStyle::Italic | FontStyle::Oblique => body.push_str(" font-style=\"italic\""),
            FontStyle::Normal => {}
        }
        if let Some(r) = rotation {
            let _ = write!(body, " transform=\"rotate({r},{},{})\"", pos.0, pos.1);
        }
        body.push('>');
        escape_into(body, text);
        body.push_str("</text>\n");
        Ok(())
    }

    fn estimate_text_size<TStyle: BackendTextStyle>(
        &self,
        text: &str,
        style: &TStyle,
    ) -> Result<(u32, u32), DrawingErrorKind<Self::ErrorType>> {
        let size = style.size();
        let w = text_width_px(text, size).ceil() as u32;
        let h = size.ceil() as u32;
        Ok(match style.transform() {
            FontTransform::Rotate90 | FontTransform::Rotate270 => (h, w),
            _ => (w, h),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escaping_covers_markup_and_control_characters() {
        let mut s = String::new();
        escape_into(&mut s, "a<b & \"c\" 'd'>\u{1}");
        assert_eq!(s, "a&lt;b &amp; &quot;c&quot; &apos;d&apos;&gt; ");
    }

    #[test]
    fn text_width_grows_with_text_and_size() {
        assert!(text_width_px("1000", 12.0) > text_width_px("10", 12.0));
        assert!((text_width_px("mm", 20.0) - 2.0 * text_width_px("mm", 10.0)).abs() < 1e-12);
    }
}
