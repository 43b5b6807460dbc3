//! The hand-written SVG plot: tick placement, equal aspect, and safe output for odd input.

use pdnav_report::svg::{escape, ticks, Plot, Series, Style};

#[test]
fn ticks_are_round_numbers_inside_the_range() {
    let t = ticks(0.0, 1.0);
    let labels: Vec<&str> = t.iter().map(|(_, l)| l.as_str()).collect();
    assert_eq!(labels, ["0.0", "0.2", "0.4", "0.6", "0.8", "1.0"]);
    let t = ticks(-0.3, 23.0);
    assert_eq!(
        t.iter().map(|(v, _)| *v).collect::<Vec<_>>(),
        [0.0, 5.0, 10.0, 15.0, 20.0]
    );
    assert_eq!(t[1].1, "5");
    let t = ticks(-0.013, 0.012);
    let labels: Vec<&str> = t.iter().map(|(_, l)| l.as_str()).collect();
    assert_eq!(labels, ["-0.010", "-0.005", "0.000", "0.005", "0.010"]);
    assert!(ticks(1.0, 1.0).is_empty() && ticks(f64::NAN, 1.0).is_empty());
}

#[test]
fn equal_aspect_gives_both_axes_the_same_scale() {
    let points = vec![[0.0, 0.0], [10.0, 1.0]];
    let plot = Plot::new("t", "x", "y")
        .with_size(400.0, 200.0)
        .with_series(Series::new("a", points, Style::Line, "#000"));
    let ([x0, x1], [y0, y1]) = plot.clone().with_equal_aspect().ranges();
    assert!(((x1 - x0) / 400.0 - (y1 - y0) / 200.0).abs() < 1e-12);
    assert!(x0 < 0.0 && x1 > 10.0 && y0 < 0.0 && y1 > 1.0);
    assert!((y0 + y1 - 1.0).abs() < 1e-12, "y range centred on the data");
    let (_, [y0, y1]) = plot.ranges();
    assert!(
        (y1 - y0 - 1.1).abs() < 1e-12,
        "without equal aspect: 5 % padding only"
    );
}

#[test]
fn non_finite_points_break_the_line_and_never_reach_the_svg() {
    let svg = Plot::new("gaps", "x", "y")
        .with_series(Series::new(
            "s",
            vec![
                [0.0, 0.0],
                [1.0, f64::NAN],
                [2.0, 2.0],
                [3.0, 3.0],
                [f64::INFINITY, 1.0],
            ],
            Style::LinePoints(2.0),
            "#123456",
        ))
        .render();
    assert!(!svg.contains("NaN") && !svg.contains("inf"), "{svg}");
    assert_eq!(svg.matches("<polyline").count(), 1);
    assert_eq!(
        svg.matches("<circle").count(),
        3 + 1,
        "3 finite points + 1 legend marker"
    );
    assert!(svg.starts_with("<svg") && svg.ends_with("</svg>"));
}

#[test]
fn an_empty_or_constant_plot_still_renders() {
    let empty = Plot::new("empty", "x", "y").render();
    assert!(empty.contains("<rect") && !empty.contains("NaN"));
    let constant = Plot::new("c", "x", "y").with_series(Series::new(
        "",
        vec![[2.0, 5.0], [2.0, 5.0]],
        Style::Points(1.0),
        "#000",
    ));
    let ([x0, x1], [y0, y1]) = constant.ranges();
    assert!(x0 < 2.0 && x1 > 2.0 && y0 < 5.0 && y1 > 5.0);
    assert!(!constant.render().contains("NaN"));
}

#[test]
fn labels_are_escaped() {
    assert_eq!(
        escape("a<b & \"c\" 'd'>"),
        "a&lt;b &amp; &quot;c&quot; &#39;d&#39;&gt;"
    );
    let svg = Plot::new("<t>", "x & y", "y")
        .with_series(Series::new(
            "<s>",
            vec![[0.0, 0.0]],
            Style::Points(1.0),
            "#000",
        ))
        .render();
    assert!(svg.contains("&lt;t&gt;") && svg.contains("x &amp; y") && svg.contains("&lt;s&gt;"));
    assert!(!svg.contains("<t>") && !svg.contains("<s>"));
}
