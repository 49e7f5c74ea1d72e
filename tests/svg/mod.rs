//! Shared by the picture tests: a small SVG reader (the elements of a document with their
//! attributes and text, and the series found by their `class` tokens) and the paper
//! engagement with estimates drawn on it.
#![allow(dead_code)] // each test binary uses its own part

use std::collections::BTreeMap;

use nalgebra::{Matrix2, Vector2};
use quick_xml::events::Event;
use towed_tma::report::plot::{Engagement, EngagementOptions, Estimate, EstimateSeries};
use towed_tma::scenario::Scenario;

/// One SVG element: its name, attributes and text content.
#[derive(Debug, Clone)]
pub struct El {
    pub name: String,
    pub attrs: BTreeMap<String, String>,
    pub text: String,
}

impl El {
    pub fn class_has(&self, token: &str) -> bool {
        self.attrs
            .get("class")
            .is_some_and(|c| c.split_whitespace().any(|t| t == token))
    }

    pub fn attr(&self, k: &str) -> &str {
        self.attrs.get(k).map_or("", String::as_str)
    }

    /// Number of vertices of a polyline or polygon.
    pub fn points(&self) -> usize {
        self.attr("points").split_whitespace().count()
    }
}

/// Parses an SVG document with quick-xml (panicking on malformed XML) into its elements.
pub fn parse(svg: &str) -> Vec<El> {
    let mut r = quick_xml::Reader::from_str(svg);
    let mut out: Vec<El> = Vec::new();
    let mut open: Vec<usize> = Vec::new();
    loop {
        let ev = r.read_event().expect("the SVG is well-formed XML");
        let is_start = matches!(ev, Event::Start(_));
        match ev {
            Event::Start(e) | Event::Empty(e) => {
                let name = String::from_utf8(e.name().as_ref().to_vec()).unwrap();
                let mut attrs = BTreeMap::new();
                for a in e.attributes() {
                    let a = a.expect("well-formed attribute");
                    attrs.insert(
                        String::from_utf8(a.key.as_ref().to_vec()).unwrap(),
                        a.unescape_value().expect("attribute value").into_owned(),
                    );
                }
                out.push(El {
                    name,
                    attrs,
                    text: String::new(),
                });
                if is_start {
                    open.push(out.len() - 1);
                }
            }
            Event::End(_) => {
                open.pop().expect("balanced tags");
            }
            Event::Text(t) => {
                if let Some(&i) = open.last() {
                    out[i].text.push_str(&t.decode().unwrap());
                }
            }
            Event::GeneralRef(g) => {
                let name = g.decode().unwrap().into_owned();
                let c = match name.as_str() {
                    "lt" => "<",
                    "gt" => ">",
                    "amp" => "&",
                    "quot" => "\"",
                    "apos" => "'",
                    other => panic!("unexpected entity &{other};"),
                };
                if let Some(&i) = open.last() {
                    out[i].text.push_str(c);
                }
            }
            Event::Eof => break,
            _ => {}
        }
    }
    assert!(open.is_empty(), "unclosed elements");
    assert_eq!(out.first().map(|e| e.name.as_str()), Some("svg"));
    out
}

/// Plot elements (not legend swatches) whose class has every token.
pub fn series<'a>(els: &'a [El], tokens: &[&str]) -> Vec<&'a El> {
    els.iter()
        .filter(|e| !e.class_has("legend") && tokens.iter().all(|t| e.class_has(t)))
        .collect()
}

pub fn texts(els: &[El]) -> Vec<&str> {
    els.iter()
        .filter(|e| e.name == "text")
        .map(|e| e.text.as_str())
        .collect()
}

/// The default scenario's engagement.
pub fn paper_engagement() -> Engagement {
    Engagement::from_scenario(&Scenario::paper(), &EngagementOptions::default())
        .expect("the default scenario's engagement")
}

/// Estimates near the target's nominal track, standard deviations shrinking from 60 m to
/// 15 m (small enough for every ellipse to be inside the overview, none clipped).
pub fn estimates_on_target(
    e: &Engagement,
    filter: &str,
    sensor: &str,
    every: usize,
) -> EstimateSeries {
    let tgt = e.target.as_ref().unwrap();
    let estimates = (0..10)
        .map(|k| {
            let i = (k * 18).min(tgt.t_s.len() - 1);
            let s = 60.0 - 5.0 * k as f64;
            let c = 0.3 * s * s;
            Estimate {
                t_s: tgt.t_s[i],
                pos: tgt.pos[i] + Vector2::new(-150.0, 20.0),
                cov: Matrix2::new(s * s, c, c, 0.5 * s * s),
            }
        })
        .collect();
    EstimateSeries {
        filter: filter.to_string(),
        sensor: sensor.to_string(),
        estimates,
        ellipse_every: every,
    }
}
