//! The loop file's spelling of the shaped elements (issue 24 item 5): each kind and key read into
//! the library's element, and each bad value refused naming its key.

use dfstab::loopfile::parse;
use dfstab::nonlinearity::Element;
use dfstab::statics::shapes::{Coefficients, Table};
use dfstab::statics::StaticNonlinearity;

fn element(body: &str) -> dfstab::Result<Element> {
    let text = format!("[linear]\nnum = [7.0]\nden = [1.0, 3.0, 2.0, 0.0]\n[nonlinearity]\n{body}");
    Ok(parse(&text)?
        .build()?
        .element
        .single()
        .expect("one element"))
}

fn stat(e: StaticNonlinearity) -> Element {
    Element::Static { element: e }
}

#[test]
fn every_shape_reads_into_its_element() {
    assert_eq!(
        element("kind = \"table\"\npoints = [[-1.0, -2.0], [0, 0], [2.0, 1.0]]\n").unwrap(),
        stat(StaticNonlinearity::Table {
            points: Table::new(&[(-1.0, -2.0), (0.0, 0.0), (2.0, 1.0)]).unwrap()
        })
    );
    assert_eq!(
        element("kind = \"table\"\npoints = [[-1.0, -2.0], [2.0, 1.0]]\ninput_offset = 0.5\noutput_offset = 1\n")
            .unwrap(),
        stat(StaticNonlinearity::Table {
            points: Table::new(&[(-1.5, -1.0), (1.5, 2.0)]).unwrap()
        })
    );
    assert_eq!(
        element(
            "kind = \"polynomial\"\ncoefficients = [0.0, 1.0, 0.0, -0.2]\ninput_offset = 0.1\n"
        )
        .unwrap(),
        stat(StaticNonlinearity::Polynomial {
            coefficients: Coefficients::new(&[0.0, 1.0, 0.0, -0.2]).unwrap(),
            input_offset: 0.1,
            output_offset: 0.0,
        })
    );
    assert_eq!(
        element("kind = \"three-level-relay\"\nlevel = 2.0\nlimit = 0.3\noutput_offset = -0.1\n")
            .unwrap(),
        stat(StaticNonlinearity::ThreeLevelRelay {
            level: 2.0,
            half_width: 0.3,
            input_offset: 0.0,
            output_offset: -0.1,
        })
    );
    assert_eq!(
        element("kind = \"saturation\"\nlower = -0.5\nupper = 1.0\n").unwrap(),
        stat(StaticNonlinearity::AsymmetricSaturation {
            slope: 1.0,
            lower: -0.5,
            upper: 1.0,
            input_offset: 0.0,
            output_offset: 0.0,
        })
    );
    // A symmetric saturation with an offset is the asymmetric one with it; without, unchanged.
    assert_eq!(
        element("kind = \"saturation\"\nlimit = 2.0\nslope = 0.5\ninput_offset = 0.2\n").unwrap(),
        stat(StaticNonlinearity::AsymmetricSaturation {
            slope: 0.5,
            lower: -1.0,
            upper: 1.0,
            input_offset: 0.2,
            output_offset: 0.0,
        })
    );
    assert_eq!(
        element("kind = \"saturation\"\nlimit = 2.0\n").unwrap(),
        stat(StaticNonlinearity::Saturation {
            slope: 1.0,
            breakpoint: 2.0
        })
    );
}

#[test]
fn bad_shapes_are_refused_naming_the_key() {
    let msg = |body: &str| element(body).unwrap_err().to_string();
    let cases = [
        ("kind = \"table\"\npoints = []\n", "points"),
        ("kind = \"table\"\n", "points"),
        (
            "kind = \"table\"\npoints = [[0.0, 0.0], [0.0, 1.0]]\n",
            "increasing",
        ),
        (
            "kind = \"table\"\npoints = [[0.0, 0.0, 1.0], [1.0, 1.0]]\n",
            "pairs",
        ),
        (
            "kind = \"table\"\npoints = [[0.0, 0.0], [1.0, 1.0]]\nslope = 2.0\n",
            "slope",
        ),
        ("kind = \"polynomial\"\ncoefficients = []\n", "coefficients"),
        ("kind = \"polynomial\"\n", "coefficients"),
        ("kind = \"saturation\"\nlower = 1.0\nupper = 1.0\n", "lower"),
        ("kind = \"saturation\"\nlower = -1.0\n", "upper"),
        (
            "kind = \"saturation\"\nlower = -1.0\nupper = 1.0\nlimit = 1.0\n",
            "limit",
        ),
        ("kind = \"three-level-relay\"\nlimit = 0.0\n", "limit"),
        ("kind = \"relay\"\ninput_offset = 0.1\n", "input_offset"),
        (
            "kind = \"backlash\"\nlimit = 0.1\noutput_offset = 0.1\n",
            "output_offset",
        ),
        (
            "kind = \"dead-zone\"\nlimit = 0.1\ninput_offset = nan\n",
            "input_offset",
        ),
    ];
    for (body, key) in cases {
        let m = msg(body);
        assert!(m.contains(key), "{body:?}: {m}");
        assert!(!m.contains('\n'), "{m}");
    }
}
