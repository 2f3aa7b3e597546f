//! Figures explain themselves: a single point still shows, cost panels carry a colour bar of
//! the colours they use, every feature layer gets its own labelled panel, and tick labels
//! are short.

use mmp::nav::demo::features_figure;
use mmp::nav::{generate_dataset, NavSynth};
use mmp::render::figure::{
    cost_panel, short_number, Figure, Key, LegendPosition, LineChart, Series, TickLabels,
};
use mmp::render::{viridis, Canvas};

fn count(img: &Canvas, c: [u8; 3]) -> usize {
    img.pixels.chunks_exact(3).filter(|p| *p == c).count()
}

#[test]
fn one_point_per_series_is_still_drawn() {
    let pts = [(3.0, 5.0)];
    let img = LineChart {
        title: "one point",
        x_label: "x",
        y_label: "y",
        series: vec![Series {
            label: "only",
            color: [200, 0, 0],
            points: &pts,
            dashed: false,
        }],
        notes: vec![],
        width: 480,
        height: 320,
        legend_at: LegendPosition::UpperRight,
        x_ticks: TickLabels::Plain,
    }
    .render()
    .unwrap();
    assert_eq!((img.width, img.height), (480, 320));
    // the marker (and the legend's line) in the series colour
    assert!(
        count(&img, [200, 0, 0]) > 40,
        "{}",
        count(&img, [200, 0, 0])
    );
}

#[test]
fn cost_panels_carry_their_colour_bar() {
    let (rows, cols) = (20, 30);
    let cost: Vec<f64> = (0..rows * cols).map(|i| 1.0 + (i % cols) as f64).collect();
    let panel = cost_panel("cost", rows, cols, &cost, 4);
    assert!(panel.colour_bar.is_some());
    let bare = Figure {
        panels: vec![panel.clone()],
        ..Default::default()
    };
    let img = bare.render().unwrap();
    // the bar runs from the darkest to the brightest colour of the map, below the raster
    let below = Canvas {
        width: img.width,
        height: img.height - (26 + rows * 4),
        pixels: img.pixels[img.width * 3 * (26 + rows * 4)..].to_vec(),
    };
    assert!(count(&below, viridis(0.0)) > 0 && count(&below, viridis(1.0)) > 0);
    // a legend adds a row: start and goal markers in their colours
    let with_legend = Figure {
        legend: vec![Key::Start, Key::Goal],
        ..bare
    }
    .render()
    .unwrap();
    assert!(with_legend.height > img.height);
    assert!(count(&with_legend, mmp::render::START) > count(&img, mmp::render::START));
    assert!(count(&with_legend, mmp::render::GOAL) > count(&img, mmp::render::GOAL));
}

#[test]
fn every_feature_layer_has_a_named_panel() {
    let ds = generate_dataset(&NavSynth {
        size: 24,
        maps: 1,
        paths: 1,
        ..Default::default()
    })
    .unwrap();
    let fig = features_figure(&ds.maps[0].map, &ds.feature_names, 2);
    let titles: Vec<&str> = fig.panels.iter().map(|p| p.title.as_str()).collect();
    assert_eq!(
        titles,
        ds.feature_names
            .iter()
            .map(String::as_str)
            .collect::<Vec<_>>()
    );
    assert!(titles.contains(&"slope") && titles.iter().any(|t| t.starts_with("near_")));
    assert!(fig.panels.iter().all(|p| p.colour_bar.is_some()));
    fig.render().unwrap();
}

#[test]
fn tick_labels_are_short() {
    assert_eq!(short_number(0.25), "0.25");
    assert_eq!(short_number(1.0), "1");
    assert_eq!(short_number(32.34), "32.3");
    assert_eq!(short_number(122.4), "122");
    assert_eq!(short_number(0.0), "0");
    assert_eq!(short_number(2.5e-5), "2.50e-5");
}
