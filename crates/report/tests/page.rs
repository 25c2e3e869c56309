//! The report page: a view's overlay puts each keypoint where it projects, the heat map's
//! colours follow the weights, text renders with the embedded font, and the written page
//! links every PNG it wrote, escapes names (the label-free quality tables' too) and replaces
//! only a previous report.

use eval::evaluation::{BodyLength, MethodResult, SplitSummary, CENTROID_ROW, MODEL_ROW};
use eval::metrics::{ErrorTable, Metrics};
use eval::Evaluation;
use image::{Rgb, RgbImage};
use quality::track::TrackTally;
use quality::views::ViewTally;
use quality::{Quality, QualityOptions, SessionFigures};
use report::page::html::escape;
use report::page::overlay::{draw_view, ViewOverlay};
use report::page::plots::{heat_colour, heat_map, loss_curves, Curve, Pose3dView};
use report::page::{write_report, FrameSet, ReportInput, ReportPageError};

const BLACK: Rgb<u8> = Rgb([0, 0, 0]);

#[test]
fn view_overlay_puts_the_keypoint_colour_at_the_enlarged_projection() {
    let view = ViewOverlay {
        camera: "cam0".into(),
        frame: RgbImage::new(16, 16),
        keypoints: vec![Some([4.0, 10.0]), None],
        truth: vec![],
    };
    let palette = [[200, 10, 10], [10, 200, 10]];
    let image = draw_view(&view, &[], &palette, 4);
    assert_eq!((image.width(), image.height()), (64, 64));
    // Pixel centre 4 of a 16-pixel image is (4 + 0.5) * 4 - 0.5 = 17.5 in the 64-pixel one.
    for (x, y) in [(17, 41), (18, 42), (17, 42), (18, 41)] {
        assert_eq!(*image.get_pixel(x, y), Rgb([200, 10, 10]));
    }
    assert_eq!(*image.get_pixel(30, 30), BLACK);
}

#[test]
fn heat_colour_darkens_strictly_with_the_weight() {
    let luminance = |c: [u8; 3]| 0.299 * c[0] as f64 + 0.587 * c[1] as f64 + 0.114 * c[2] as f64;
    let levels: Vec<f64> = (0..=20)
        .map(|i| luminance(heat_colour(i as f64 / 20.0)))
        .collect();
    assert!(levels.windows(2).all(|w| w[1] < w[0]), "{levels:?}");
    assert_eq!(heat_colour(0.0), [255, 255, 255]);
}

#[test]
fn heat_map_cells_show_the_colour_of_their_weight() {
    let weights = vec![
        vec![0.0, 2.0, 0.5],
        vec![2.0, 0.0, 1.0],
        vec![0.5, 1.0, 0.0],
    ];
    let map = heat_map(&weights).expect("heat map");
    for (r, row) in weights.iter().enumerate() {
        for (c, &w) in row.iter().enumerate() {
            let (x, y) = map.cell_centres[r][c];
            // A few pixels off the centre, clear of the printed value.
            let pixel = map.image.get_pixel(x as u32, (y - 14) as u32).0;
            assert_eq!(pixel, heat_colour(w / 2.0), "cell ({r}, {c})");
        }
    }
    let (x01, _) = map.cell_centres[0][1];
    let (x00, y00) = map.cell_centres[0][0];
    let (_, y10) = map.cell_centres[1][0];
    assert!(
        x01 > x00 && y10 > y00,
        "row 0 at the top, column 0 at the left"
    );
}

#[test]
fn text_renders_with_the_embedded_font() {
    let curves = vec![Curve {
        name: "total".into(),
        points: vec![(1.0, 3.0), (2.0, 2.0), (3.0, 1.5)],
    }];
    let image = loss_curves(&curves, 1).expect("loss curves");
    // The caption strip above the plot holds only text: dark pixels mean glyphs were drawn.
    let dark = (0..image.width())
        .flat_map(|x| (0..24).map(move |y| (x, y)))
        .filter(|&(x, y)| image.get_pixel(x, y).0.iter().all(|&c| c < 128))
        .count();
    assert!(dark > 20, "{dark} dark pixels in the caption");
}

fn metrics(v: f64) -> Metrics {
    Metrics {
        mpjpe: v,
        mean_shift_mpjpe: v,
        pmpjpe: v,
        n_mpjpe: v,
    }
}

fn row(name: &str, v: f64) -> MethodResult {
    MethodResult {
        name: name.into(),
        errors: ErrorTable {
            per_joint: vec![metrics(v), metrics(2.0 * v)],
            mean: metrics(1.5 * v),
            frames: 10,
        },
        percent_of_body_length: metrics(v),
    }
}

fn input() -> ReportInput {
    let frame = RgbImage::from_pixel(32, 24, Rgb([40, 40, 40]));
    let view = |name: &str| ViewOverlay {
        camera: name.into(),
        frame: frame.clone(),
        keypoints: vec![Some([5.0, 5.0]), Some([20.0, 12.0])],
        truth: vec![Some([6.0, 6.0])],
    };
    ReportInput {
        title: "run <b>&</b>".into(),
        facts: vec![("dataset".into(), "/data/\"rats\"".into())],
        notes: vec!["no <video>".into()],
        curves: vec![Curve {
            name: "total".into(),
            points: vec![(1.0, 2.0), (2.0, 1.0)],
        }],
        edge_weights: Some(vec![vec![0.0, 1.0], vec![1.0, 0.0]]),
        edges: vec![([0, 1], 1.0)],
        frames: vec![FrameSet {
            caption: "session <s1>, frame 3".into(),
            views: vec![view("cam<0>"), view("cam1")],
        }],
        poses: vec![(
            "session s1, frame 3".into(),
            Pose3dView {
                keypoints: vec![[0.0, 0.0, 0.0], [1.0, 0.5, 0.2]],
                edges: vec![([0, 1], 1.0)],
                truth: vec![[0.1, 0.1, 0.0]],
            },
        )],
        evaluation: Some(Evaluation {
            regressor: "linear".into(),
            joint_names: vec!["nose".into(), "tail<base>".into()],
            prediction_joints: 2,
            body_length: BodyLength {
                value: 10.0,
                definition: "given".into(),
            },
            train: SplitSummary::default(),
            test: SplitSummary::default(),
            on_body: None,
            on_body_tight: None,
            validation: None,
            train_fit: None,
            rows: vec![row(MODEL_ROW, 1.0), row(CENTROID_ROW, 3.0)],
        }),
        quality: Some(quality()),
        video: None,
    }
}

/// Label-free figures of one session: camera `cam<0>` sees 3 of 4 projections on the subject;
/// keypoint `nose` moves 2 per frame at the median while still.
fn quality() -> Quality {
    let names = vec!["nose".to_string(), "tail<base>".to_string()];
    let mut track = TrackTally::new(&names);
    track.still[0] = vec![1.0, 3.0];
    track.moving[0] = vec![10.0];
    track.checked_steps = 3;
    let figures = SessionFigures {
        session: "s1".into(),
        source: "s1.npz".into(),
        track,
        views: vec![ViewTally {
            camera: "cam<0>".into(),
            frames: 2,
            no_foreground: 0,
            outside_image: 0,
            projections: 4,
            inside: 3,
        }],
    };
    Quality::new(&[figures], &QualityOptions::default()).expect("quality")
}

/// The `src="..."` targets of the page.
fn sources(html: &str) -> Vec<String> {
    html.split("src=\"")
        .skip(1)
        .filter_map(|rest| rest.split('"').next().map(str::to_string))
        .collect()
}

#[test]
fn page_links_every_picture_written_and_nothing_else() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = dir.path().join("report");
    let written = write_report(&out, &input()).expect("report");
    let html = std::fs::read_to_string(&written.index).expect("index");
    let mut linked = sources(&html);
    linked.sort();
    let mut on_disk: Vec<String> = std::fs::read_dir(&out)
        .expect("listing")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".png"))
        .collect();
    on_disk.sort();
    assert_eq!(linked, on_disk);
    assert_eq!(written.images.len(), 7, "{:?}", written.images);
    for image in &written.images {
        assert!(image.is_file(), "{}", image.display());
        image::open(image).expect("a readable PNG");
    }
    assert!(!html.contains("http://") && !html.contains("https://") && !html.contains("<script"));
    let leftovers: Vec<_> = std::fs::read_dir(dir.path()).expect("listing").collect();
    assert_eq!(leftovers.len(), 1, "no temporary folder left behind");
}

#[test]
fn page_escapes_names() {
    let dir = tempfile::tempdir().expect("temp dir");
    let written = write_report(&dir.path().join("r"), &input()).expect("report");
    let html = std::fs::read_to_string(&written.index).expect("index");
    assert!(html.contains("run &lt;b&gt;&amp;&lt;/b&gt;"));
    assert!(html.contains("cam&lt;0&gt;"));
    assert!(html.contains("tail&lt;base&gt;"));
    assert!(html.contains("/data/&quot;rats&quot;"));
    assert!(html.contains("<td>cam&lt;0&gt;</td><td>2</td><td>75.0 %</td><td>0.0 %</td>"));
    assert!(html.contains("<td>nose</td><td>3.00</td><td>2.00</td><td>10.00</td>"));
    assert!(!html.contains("<b>") && !html.contains("<s1>") && !html.contains("no <video>"));
    assert_eq!(escape("a<'&\">"), "a&lt;&#39;&amp;&quot;&gt;");
}

#[test]
fn rewriting_replaces_a_report_but_not_another_folder() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = dir.path().join("report");
    write_report(&out, &input()).expect("first");
    let mut smaller = input();
    smaller.frames.clear();
    smaller.poses.clear();
    let written = write_report(&out, &smaller).expect("second");
    assert!(
        !out.join("overlay-00.png").exists(),
        "the old report's files are gone"
    );
    assert_eq!(written.images.len(), 5);
    let other = dir.path().join("mine");
    std::fs::create_dir(&other).expect("mkdir");
    std::fs::write(other.join("notes.txt"), "keep").expect("write");
    let refused = write_report(&other, &smaller);
    assert!(matches!(
        refused,
        Err(ReportPageError::Output(files::OutputError::Foreign { .. }))
    ));
    assert!(other.join("notes.txt").is_file());
    // A folder holding an index.html beside the user's own files is not taken for a report,
    // and a user's file put into a report folder survives the next report.
    std::fs::write(other.join("index.html"), "mine").expect("write");
    assert!(write_report(&other, &smaller).is_err());
    std::fs::write(out.join("notes.txt"), "keep").expect("write");
    let refused = write_report(&out, &smaller).expect_err("refused");
    assert!(refused.to_string().contains("notes.txt"), "{refused}");
    assert_eq!(
        std::fs::read_to_string(out.join("notes.txt")).unwrap(),
        "keep"
    );
    assert!(out.join("index.html").is_file());
    // A report of an earlier version (no marker) is taken over when it holds only its page
    // and the files the page shows, and refused when it holds anything else.
    std::fs::remove_file(out.join("notes.txt")).expect("remove");
    std::fs::remove_file(out.join(files::output::MARKER)).expect("remove");
    write_report(&out, &smaller).expect("an unmarked report is the report's");
    std::fs::remove_file(out.join(files::output::MARKER)).expect("remove");
    std::fs::write(out.join("notes.txt"), "keep").expect("write");
    assert!(write_report(&out, &smaller).is_err());
    assert_eq!(
        std::fs::read_to_string(out.join("notes.txt")).unwrap(),
        "keep"
    );
}
