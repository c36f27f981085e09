//! The lab's server, through its router: request validation (400 and 413 with a message),
//! frames equal to the renderer's bytes, patch semantics, and round trips of the scene
//! descriptions the page starts from.

use super::catalog::{Catalog, PHONG_GRID};
use super::request::LabRequest;
use super::*;
use axum::body::to_bytes;
use axum::http::Request;
use illum::Scene;
use serde_json::{json, Value as Json};
use std::path::Path;
use tower::ServiceExt;

fn scenes_folder() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes")
}

fn lab() -> Arc<Lab> {
    match Catalog::new(None, &scenes_folder()) {
        Ok(c) => Lab::new(c),
        Err(f) => panic!("the catalog does not load: {f:?}"),
    }
}

async fn send(lab: &Arc<Lab>, req: Request<Body>) -> (StatusCode, HeaderMap, Vec<u8>) {
    let response = router(lab.clone()).oneshot(req).await.expect("infallible");
    let status = response.status();
    let headers = response.headers().clone();
    let body = to_bytes(response.into_body(), usize::MAX)
        .await
        .expect("a body");
    (status, headers, body.to_vec())
}

fn post(path: &str, body: impl Into<Body>) -> Request<Body> {
    Request::post(path).body(body.into()).expect("a request")
}

async fn post_json(lab: &Arc<Lab>, path: &str, body: &Json) -> (StatusCode, HeaderMap, Vec<u8>) {
    send(lab, post(path, body.to_string())).await
}

/// The `error` message of a refused request, checking its status.
async fn refused(lab: &Arc<Lab>, path: &str, body: &Json, status: StatusCode) -> String {
    let (got, _, bytes) = post_json(lab, path, body).await;
    let text = String::from_utf8_lossy(&bytes).into_owned();
    assert_eq!(got, status, "{body} answered {text}");
    let v: Json = serde_json::from_slice(&bytes).expect("the error is JSON");
    v["error"].as_str().expect("an error message").to_owned()
}

#[tokio::test]
async fn bad_json_is_a_400_with_a_message() {
    let lab = lab();
    let (status, _, body) = send(&lab, post("/api/render", "{\"scene\": ")).await;
    assert_eq!(status, StatusCode::BAD_REQUEST);
    let v: Json = serde_json::from_slice(&body).unwrap();
    let m = v["error"].as_str().unwrap();
    assert!(m.starts_with("bad request JSON: EOF"), "{m}");

    let m = refused(
        &lab,
        "/api/render",
        &json!({"scene": PHONG_GRID, "lights": []}),
        StatusCode::BAD_REQUEST,
    )
    .await;
    assert!(m.contains("unknown field `lights`"), "{m}");
    let m = refused(&lab, "/api/render", &json!([1, 2]), StatusCode::BAD_REQUEST).await;
    assert!(m.starts_with("bad request JSON: invalid type"), "{m}");
    let m = refused(
        &lab,
        "/api/explain",
        &json!({"state": {"scene": PHONG_GRID}, "x": -1, "y": 0}),
        StatusCode::BAD_REQUEST,
    )
    .await;
    assert!(m.contains("invalid value: integer `-1`"), "{m}");
}

#[tokio::test]
async fn out_of_range_values_are_400s_that_say_what_was_expected() {
    let lab = lab();
    let cases: Vec<(Json, &str)> = vec![
        (
            json!({"image": {"width": 2000, "height": 100}}),
            "`image.width` is 2000: expected at most 1024 pixels (the lab limit)",
        ),
        (
            json!({"image": {"width": 0}}),
            "`image.width` is 0: expected an integer in 1..=32768",
        ),
        (
            json!({"image": {"samples": 4}}),
            "`image.samples`: the lab sets only image.width and image.height",
        ),
        (
            json!({"material": [{"set": {"n": 5000}}]}),
            "`material.ks0_n0.n` is 5000: expected at most 1000 (the lab limit)",
        ),
        (
            json!({"material": [{"set": {"n": -2}}]}),
            "`material.ks0_n0.n` is -2: expected a number ≥ 0",
        ),
        (
            json!({"material": [{"set": {"ks": "shiny"}}]}),
            "`material.ks0_n0.ks`: wrong type: found string \"shiny\", expected a number",
        ),
        (
            json!({"material": [{"set": {"Ks": 1}}]}),
            "`material.set.Ks`: the lab sets the material keys ka, kd, ks",
        ),
        (
            json!({"material": [{"target": "chrome", "set": {"ks": 1}}]}),
            "the scene has no material `chrome`: expected one of ks0_n0",
        ),
        (
            json!({"material": [{"set": {"ks": null}}]}),
            "`material.*.ks` is null: expected a value",
        ),
        (
            json!({"shading": {"max_depth": 20}}),
            "`shading.max_depth` is 20: expected at most 8 bounces (the lab limit)",
        ),
        (
            json!({"shading": {"model": "toon"}}),
            r#"`shading.model` is "toon": expected one of "ambient", "lambert", "phong", "blinn-phong", "gl""#,
        ),
        (
            json!({"shading": {"glossy": true}}),
            "`shading.glossy`: unknown key `glossy`, expected one of `model`",
        ),
        (
            json!({"light": vec![json!({"kind": "point", "position": [0, 0, 1]}); 9]}),
            "`light[8]`: the scene has 9 lights, expected at most 8 (the lab limit)",
        ),
        (
            json!({"light": [{"kind": "point"}]}),
            "`light[0]` of kind \"point\" needs `position`",
        ),
        (
            json!({"light": [{"kind": "point", "position": [0, 0, 1], "attenuation": {"kc": 0, "kl": 0, "kq": 0}}]}),
            "`light[0].attenuation` has kc = kl = kq = 0: the factor would be infinite",
        ),
        (json!({"light": [7]}), "`light[0]` is 7: expected a table"),
        (
            json!({"light": [{"kind": "point", "position": [0, 0, "up"]}]}),
            "`light[0].position`: wrong type",
        ),
        (
            json!({"shading": {"shadows": 1}}),
            "`shading.shadows`: wrong type: found integer `1`, expected true or false",
        ),
        (
            json!({"depth_cue": {"front": 10, "back": 5}}),
            "`depth_cue.back` is 5: expected a distance beyond `front` (10)",
        ),
        (
            json!({"depth_cue": true}),
            "`depth_cue` is true: expected a table",
        ),
        (
            json!({"shading": {"model": "gl"}, "material": [{"set": {"n": 500}}]}),
            "`material.ks0_n0.n` is 500: the gl model takes shininess in [0, 128]",
        ),
    ];
    for (mut body, expected) in cases {
        body["scene"] = json!(PHONG_GRID);
        let m = refused(&lab, "/api/render", &body, StatusCode::BAD_REQUEST).await;
        assert!(m.starts_with(expected), "{body}: {m}");
        // The explain endpoint checks the same way.
        let m = refused(
            &lab,
            "/api/explain",
            &json!({"state": body, "x": 0, "y": 0}),
            StatusCode::BAD_REQUEST,
        )
        .await;
        assert!(m.starts_with(expected), "{body}: {m}");
    }
    let m = refused(
        &lab,
        "/api/render",
        &json!({"scene": "figure:nope"}),
        StatusCode::BAD_REQUEST,
    )
    .await;
    assert!(m.starts_with("there is no scene `figure:nope`"), "{m}");
    let m = refused(
        &lab,
        "/api/explain",
        &json!({"state": {"scene": PHONG_GRID, "image": {"width": 64, "height": 32}}, "x": 64, "y": 0}),
        StatusCode::BAD_REQUEST,
    )
    .await;
    assert_eq!(
        m,
        "pixel (64, 0) is outside the 64×32 image: expected 0 ≤ x < 64, 0 ≤ y < 32"
    );
    let m = refused(
        &lab,
        "/api/render?format=gif",
        &json!({"scene": PHONG_GRID}),
        StatusCode::BAD_REQUEST,
    )
    .await;
    assert!(m.contains("expected \"rgba\""), "{m}");
}

#[tokio::test]
async fn an_oversized_body_is_a_413() {
    let lab = lab();
    let mut big = json!({"scene": PHONG_GRID, "material": [{"set": {}}]});
    big["material"][0]["set"]["ks"] = json!(" ".repeat(70 * 1024));
    let m = refused(&lab, "/api/render", &big, StatusCode::PAYLOAD_TOO_LARGE).await;
    assert_eq!(m, "the request body is larger than 64 KiB");
    // A length announced beyond the limit is refused before the body is read.
    let req = Request::post("/api/render")
        .header(header::CONTENT_LENGTH, "1000000")
        .body(Body::from("{}"))
        .unwrap();
    let (status, _, _) = send(&lab, req).await;
    assert_eq!(status, StatusCode::PAYLOAD_TOO_LARGE);
}

/// Render `body` through the API and return the RGBA bytes, checking the headers.
async fn frame(lab: &Arc<Lab>, body: &Json) -> (Vec<u8>, bool) {
    let (status, headers, bytes) = post_json(lab, "/api/render", body).await;
    assert_eq!(
        status,
        StatusCode::OK,
        "{body}: {}",
        String::from_utf8_lossy(&bytes)
    );
    let w: usize = headers["x-image-width"].to_str().unwrap().parse().unwrap();
    let h: usize = headers["x-image-height"].to_str().unwrap().parse().unwrap();
    assert_eq!(bytes.len(), w * h * 4);
    assert!(headers["server-timing"]
        .to_str()
        .unwrap()
        .contains("shade;dur="));
    (bytes, headers["x-hits-cached"] == "1")
}

/// `GET /api/scene?id=ID`: the scene's description for the page.
async fn describe(lab: &Arc<Lab>, id: &str) -> Json {
    let uri = format!("/api/scene?id={id}");
    let (status, _, bytes) =
        send(lab, Request::get(uri.as_str()).body(Body::empty()).unwrap()).await;
    assert_eq!(status, StatusCode::OK, "{id}");
    serde_json::from_slice(&bytes).unwrap()
}

fn rgb_of(rgba: &[u8]) -> Vec<u8> {
    rgba.chunks_exact(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect()
}

/// The scene a request makes, through the same path as the endpoints.
async fn scene_of(lab: &Arc<Lab>, body: &Json) -> Scene {
    let req = LabRequest::parse(body.to_string().as_bytes()).expect("parses");
    let base = lab.catalog.get(&req.scene).await.expect("a scene");
    req.apply(&base).expect("applies")
}

#[tokio::test]
async fn frames_have_the_renderers_bytes_with_and_without_kept_hits() {
    let lab = lab();
    let requests = [
        json!({"scene": PHONG_GRID, "image": {"width": 96, "height": 54}}),
        json!({"scene": PHONG_GRID, "image": {"width": 96, "height": 54},
               "material": [{"set": {"ks": 0.8, "n": 300}}], "shading": {"model": "blinn-phong"}}),
        json!({"scene": PHONG_GRID, "image": {"width": 96, "height": 54},
               "shading": {"viewer": "infinite"},
               "light": [{"kind": "point", "position": [5, 5, 10], "intensity": [1, 0.5, 0.2],
                          "attenuation": {"kc": 1, "kl": 0.05, "kq": 0.01}}],
               "depth_cue": {"front": 15, "back": 25, "color": [0.2, 0.3, 0.4]}}),
        json!({"scene": "figure:attenuation-faces:2", "image": {"width": 64, "height": 64}}),
        json!({"scene": "figure:refraction", "image": {"width": 64, "height": 48}}),
        json!({"scene": "scenes/depth-cue.toml", "image": {"width": 80, "height": 40},
               "depth_cue": false}),
    ];
    for body in &requests {
        let expected = illum::render(&scene_of(&lab, body).await).to_rgb8(illum::Encoding::Linear);
        let (first, _) = frame(&lab, body).await;
        assert_eq!(rgb_of(&first), expected, "{body}");
        let (again, cached) = frame(&lab, body).await;
        assert!(cached, "{body}: the second frame reuses the hits");
        assert_eq!(rgb_of(&again), expected, "{body}");
        assert!(first.chunks_exact(4).all(|p| p[3] == 255));
    }
    // A PNG on request: the bytes `illum render` writes.
    let body = &requests[1];
    let (status, headers, png) = post_json(&lab, "/api/render?format=png", body).await;
    assert_eq!(status, StatusCode::OK);
    assert_eq!(headers[header::CONTENT_TYPE], "image/png");
    let scene = scene_of(&lab, body).await;
    let expected = illum::film::encode_png(
        &illum::render(&scene),
        scene.image.encoding,
        illum::film::Compression::Fast,
    )
    .unwrap();
    assert_eq!(png, expected);
}

#[tokio::test]
async fn a_request_patches_only_what_it_names() {
    let lab = lab();
    let base = Scene::phong_grid();
    let every = scene_of(
        &lab,
        &json!({"scene": PHONG_GRID, "material": [{"set": {"ks": 0.7, "color": [1, 0, 0]}}]}),
    )
    .await;
    for (m, b) in every.materials.iter().zip(&base.materials) {
        assert_eq!(m.material.k_s, illum_shading::Vec3A::splat(0.7));
        assert_eq!(m.material.o_d, illum_shading::Vec3A::new(1.0, 0.0, 0.0));
        assert_eq!(m.material.n, b.material.n, "n is left as it was");
        assert_eq!(m.material.k_d, b.material.k_d);
    }
    assert_eq!(every.lights, base.lights);
    assert_eq!(every.image, base.image);

    let one = scene_of(
        &lab,
        &json!({"scene": PHONG_GRID, "material": [{"target": "ks1_n2", "set": {"n": 640}}]}),
    )
    .await;
    for (m, b) in one.materials.iter().zip(&base.materials) {
        let expected = if m.name == "ks1_n2" {
            640.0
        } else {
            b.material.n
        };
        assert_eq!(m.material.n, expected);
    }

    // Every material first, then one: the later patch wins where both set a key.
    let both = scene_of(
        &lab,
        &json!({"scene": PHONG_GRID, "material": [
            {"target": null, "set": {"ks": 0.3, "n": 50}},
            {"target": "ks0_n0", "set": {"n": 7}}]}),
    )
    .await;
    for m in &both.materials {
        assert_eq!(m.material.k_s, illum_shading::Vec3A::splat(0.3));
        assert_eq!(m.material.n, if m.name == "ks0_n0" { 7.0 } else { 50.0 });
    }
    let m = refused(
        &lab,
        "/api/render",
        &json!({"scene": PHONG_GRID, "material": [{"set": {"n": 2}}, {"target": null, "set": {"n": 3}}]}),
        StatusCode::BAD_REQUEST,
    )
    .await;
    assert_eq!(
        m,
        "`material[1]` names every material again: give each material once"
    );

    let lit = scene_of(
        &lab,
        &json!({"scene": PHONG_GRID, "shading": {"ambient": 0.5, "viewer": "infinite"},
                "light": [{"kind": "directional", "direction": [0, 0, -1]},
                          {"kind": "point", "position": [1, 2, 3], "attenuation": {"d0": 2}}]}),
    )
    .await;
    assert_eq!(
        lit.shading.settings.ambient,
        illum_shading::Vec3A::splat(0.5)
    );
    assert_eq!(lit.shading.viewer, illum::scene::ViewerMode::Infinite);
    assert_eq!(lit.lights.len(), 2);
    assert_eq!(
        lit.lights[1].attenuation,
        illum_shading::Attenuation::Elementary { d0: 2.0 }
    );

    // A model for the scene replaces the materials' own, as --model does.
    let blinn = scene_of(
        &lab,
        &json!({"scene": "figure:phong-vs-blinn", "shading": {"model": "lambert"}}),
    )
    .await;
    assert!((0..blinn.materials.len())
        .all(|i| blinn.settings_for(i).model == illum_shading::Model::Lambert));
    assert_eq!(blinn.shading.settings.model, illum_shading::Model::Lambert);

    // A depth cue on, then off.
    let cued = scene_of(
        &lab,
        &json!({"scene": PHONG_GRID, "depth_cue": {"front": 1, "back": 30}}),
    )
    .await;
    assert!(matches!(
        cued.atmosphere,
        Some(illum::scene::Atmosphere::DepthCue(..))
    ));
    let off = scene_of(
        &lab,
        &json!({"scene": "figure:depth-cue", "depth_cue": false}),
    )
    .await;
    assert!(off.atmosphere.is_none());
}

/// A light's direction (zero for a point light).
fn direction_of(l: &illum_shading::Light) -> illum_shading::Vec3A {
    use illum_shading::LightKind;
    match l.kind {
        LightKind::Directional { direction } | LightKind::DirectionalSpot { direction, .. } => {
            direction
        }
        LightKind::Spot { spot, .. } => spot.direction,
        LightKind::Point { .. } => illum_shading::Vec3A::ZERO,
    }
}

fn set_direction(l: &mut illum_shading::Light, d: illum_shading::Vec3A) {
    use illum_shading::LightKind;
    match &mut l.kind {
        LightKind::Directional { direction } | LightKind::DirectionalSpot { direction, .. } => {
            *direction = d;
        }
        LightKind::Spot { spot, .. } => spot.direction = d,
        LightKind::Point { .. } => {}
    }
}

#[tokio::test]
async fn every_scene_is_described_and_its_description_sent_back_changes_nothing() {
    let lab = lab();
    let (status, _, bytes) = send(
        &lab,
        Request::get("/api/scenes").body(Body::empty()).unwrap(),
    )
    .await;
    assert_eq!(status, StatusCode::OK);
    let listing: Json = serde_json::from_slice(&bytes).unwrap();
    assert_eq!(listing["default"], PHONG_GRID);
    let ids: Vec<String> = listing["scenes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["id"].as_str().unwrap().to_owned())
        .collect();
    assert!(ids.len() >= 20, "{ids:?}");
    assert!(ids.contains(&"scenes/colored.toml".to_owned()));
    for id in &ids {
        let d = describe(&lab, id).await;
        let mut shading = d["shading"].clone();
        if d["material_models"] == json!(true) {
            shading.as_object_mut().unwrap().remove("model");
        }
        let mut body = json!({
            "scene": id,
            "image": {"width": d["image"]["width"], "height": d["image"]["height"]},
            "shading": shading,
            "light": d["light"],
        });
        if !d["depth_cue"].is_null() {
            body["depth_cue"] = d["depth_cue"].clone();
        }
        let base = lab.catalog.get(id).await.unwrap().scene.clone();
        let mut scene = scene_of(&lab, &body).await;
        if d["material_models"] != json!(true) {
            // set_model leaves the materials' own models as they were: none.
            scene.shading.settings.model = base.shading.settings.model;
        }
        // A direction is normalised again when read back: equal to within an ulp or two.
        assert_eq!(scene.lights.len(), base.lights.len(), "{id}");
        for (a, b) in scene.lights.iter_mut().zip(&base.lights) {
            let (da, db) = (direction_of(a), direction_of(b));
            assert!(
                (da - db).abs().max_element() < 1e-6,
                "{id}: {a:?} against {b:?}"
            );
            set_direction(a, db);
            assert_eq!(a, b, "{id}");
        }
        assert!(*base == scene, "{id}: the description does not round-trip");
        // Each lecture-form material's values, set by name, change nothing either.
        let grey = |v: illum_shading::Vec3A| v.x == v.y && v.y == v.z;
        for (m, b) in d["materials"]
            .as_array()
            .unwrap()
            .iter()
            .zip(&base.materials)
        {
            let k = &b.material;
            if !(grey(k.k_a) && grey(k.k_d) && grey(k.k_s)) {
                continue; // the colour form (MTL): the page shows its largest channel
            }
            let set: serde_json::Map<String, Json> =
                ["ka", "kd", "ks", "n", "color", "specular_color"]
                    .iter()
                    .map(|k| ((*k).to_owned(), m[*k].clone()))
                    .collect();
            let body = json!({"scene": id, "material": [{"target": m["name"], "set": set}]});
            assert!(
                *base == scene_of(&lab, &body).await,
                "{id}: material {}",
                m["name"]
            );
        }
    }
    let (status, _, _) = send(
        &lab,
        Request::get("/api/scene?id=nope")
            .body(Body::empty())
            .unwrap(),
    )
    .await;
    assert_eq!(status, StatusCode::BAD_REQUEST);
    let (status, _, _) = send(
        &lab,
        Request::get("/api/scene").body(Body::empty()).unwrap(),
    )
    .await;
    assert_eq!(status, StatusCode::BAD_REQUEST);
}

#[tokio::test]
async fn explain_answers_the_explanation_of_the_patched_scene() {
    let lab = lab();
    let state = json!({"scene": PHONG_GRID, "material": [{"set": {"ks": 0.5, "n": 27}}]});
    let (status, _, bytes) = post_json(
        &lab,
        "/api/explain",
        &json!({"state": state, "x": 480, "y": 270}),
    )
    .await;
    assert_eq!(status, StatusCode::OK);
    let e: Json = serde_json::from_slice(&bytes).unwrap();
    let terms = &e["samples"][0]["terms"];
    assert_eq!(terms["k_s"], json!([0.5, 0.5, 0.5]));
    assert_eq!(terms["n"], json!(27.0));
    let expected = illum::explain::explain(&scene_of(&lab, &state).await, 480, 270);
    assert_eq!(e["bytes"], json!(expected.bytes));
    let (status, headers, text) = post_json(
        &lab,
        "/api/explain?format=text",
        &json!({"state": state, "x": 480, "y": 270}),
    )
    .await;
    assert_eq!(status, StatusCode::OK);
    assert!(headers[header::CONTENT_TYPE]
        .to_str()
        .unwrap()
        .starts_with("text/plain"));
    assert!(String::from_utf8(text)
        .unwrap()
        .starts_with("pixel (480, 270)"));
}

#[tokio::test]
async fn the_page_is_served_whole() {
    let lab = lab();
    let (status, headers, bytes) = send(&lab, Request::get("/").body(Body::empty()).unwrap()).await;
    assert_eq!(status, StatusCode::OK);
    assert_eq!(headers[header::CONTENT_TYPE], "text/html; charset=utf-8");
    let page = String::from_utf8(bytes).unwrap();
    assert!(page.contains("<html lang=\"en\">"));
    // Nothing from outside: no http(s) URL in src or href.
    for attr in [
        "src=\"http",
        "href=\"http",
        "src='http",
        "href='http",
        "url(http",
        "@import",
    ] {
        assert!(!page.contains(attr), "the page loads `{attr}…`");
    }
}

#[test]
fn a_newer_render_from_the_same_page_cancels_the_older() {
    let lab = lab();
    let first = lab.start(Some("page-1"));
    let other = lab.start(Some("page-2"));
    let second = lab.start(Some("page-1"));
    assert!(first.load(Ordering::Relaxed));
    assert!(!other.load(Ordering::Relaxed) && !second.load(Ordering::Relaxed));
    lab.finish(Some("page-1"), &first); // late: does not unregister the newer one
    let third = lab.start(Some("page-1"));
    assert!(second.load(Ordering::Relaxed));
    lab.finish(Some("page-1"), &third);
    assert!(lab.in_flight.lock().unwrap().get("page-1").is_none());
    // Without an id nothing is cancelled.
    let a = lab.start(None);
    let _b = lab.start(None);
    assert!(!a.load(Ordering::Relaxed));
}

#[test]
fn only_loopback_unless_listen_any() {
    let args = |address: Option<&str>, listen_any: bool| LabOptions {
        port: 0,
        address: address.map(|a| a.parse().unwrap()),
        listen_any,
        ..LabOptions::default()
    };
    let ok = |a: &LabOptions| listen_address(a).ok().map(|s| s.ip().to_string());
    assert_eq!(ok(&args(None, false)), Some("127.0.0.1".into()));
    assert_eq!(ok(&args(Some("::1"), false)), Some("::1".into()));
    assert_eq!(
        ok(&args(Some("127.0.0.2"), false)),
        Some("127.0.0.2".into())
    );
    assert_eq!(ok(&args(Some("0.0.0.0"), false)), None);
    assert_eq!(ok(&args(Some("192.168.1.5"), false)), None);
    assert_eq!(
        ok(&args(Some("192.168.1.5"), true)),
        Some("192.168.1.5".into())
    );
    assert_eq!(ok(&args(None, true)), Some("0.0.0.0".into()));
    let Err(f) = listen_address(&args(Some("0.0.0.0"), false)) else {
        unreachable!()
    };
    assert!(matches!(f, LabError::BadInput(_)));
    assert!(f.to_string().contains("--listen-any"));
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_real_listener_on_loopback_serves_the_page() {
    let lab = lab();
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = listener.local_addr().unwrap();
    let server = tokio::spawn(async move { axum::serve(listener, router(lab)).await });
    let body = json!({"scene": PHONG_GRID, "image": {"width": 2000}}).to_string();
    let answer = tokio::task::spawn_blocking(move || {
        use std::io::{Read, Write};
        let mut stream = std::net::TcpStream::connect(addr).unwrap();
        let request = format!(
            "POST /api/render HTTP/1.1\r\nhost: {addr}\r\ncontent-length: {}\r\nconnection: close\r\n\r\n{body}",
            body.len()
        );
        stream.write_all(request.as_bytes()).unwrap();
        let mut answer = String::new();
        stream.read_to_string(&mut answer).unwrap();
        answer
    })
    .await
    .unwrap();
    assert!(answer.starts_with("HTTP/1.1 400"), "{answer}");
    assert!(
        answer.contains("`image.width` is 2000: expected at most 1024 pixels (the lab limit)"),
        "{answer}"
    );
    server.abort();
}

#[tokio::test]
async fn every_scene_of_the_picker_renders_and_explains() {
    let lab = lab();
    let ids: Vec<String> = lab
        .catalog
        .listing()
        .scenes
        .iter()
        .map(|e| e.id.clone())
        .collect();
    for id in &ids {
        let body = json!({"scene": id, "image": {"width": 40, "height": 30},
                          "shading": {"interpolation": "gouraud"}});
        let (rgba, _) = frame(&lab, &body).await;
        // In the scene's own encoding, as the page shows it.
        let scene = scene_of(&lab, &body).await;
        let expected = illum::render(&scene).to_rgb8(scene.image.encoding);
        assert!(
            rgb_of(&rgba) == expected,
            "{id}: the frame differs from the render"
        );
        let (status, _, _) = post_json(
            &lab,
            "/api/explain",
            &json!({"state": body, "x": 20, "y": 15}),
        )
        .await;
        assert_eq!(status, StatusCode::OK, "{id}");
    }
}

/// A lab served by [`server::run`] on a loopback port of its own, behind its guard.
async fn real_lab() -> (SocketAddr, tokio::task::JoinHandle<()>, Arc<Lab>) {
    let lab = lab();
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = listener.local_addr().unwrap();
    let app = app_router(lab.clone(), access::Access::new(addr, None, false));
    let server = tokio::spawn(server::run(listener, app, std::future::pending()));
    (addr, server, lab)
}

/// Send raw HTTP/1.1 and read the whole answer (the server closes: `connection: close`).
async fn raw(addr: SocketAddr, request: String) -> String {
    tokio::task::spawn_blocking(move || {
        use std::io::{Read, Write};
        let mut stream = std::net::TcpStream::connect(addr).unwrap();
        stream.write_all(request.as_bytes()).unwrap();
        let mut answer = Vec::new();
        let _ = stream.read_to_end(&mut answer);
        String::from_utf8_lossy(&answer).into_owned()
    })
    .await
    .unwrap()
}

fn render_request(host: &str, origin: Option<&str>, body: &str) -> String {
    let origin = origin.map_or(String::new(), |o| format!("origin: {o}\r\n"));
    format!(
        "POST /api/render HTTP/1.1\r\nhost: {host}\r\n{origin}content-length: {}\r\nconnection: close\r\n\r\n{body}",
        body.len()
    )
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn issue_24_a_foreign_origin_or_host_gets_403() {
    let (addr, server, _) = real_lab().await;
    let body = json!({"scene": PHONG_GRID, "image": {"width": 8, "height": 8}}).to_string();
    let own = addr.to_string();
    let local = format!("localhost:{}", addr.port());
    for (host, origin, status) in [
        (own.as_str(), None, "200"),
        (own.as_str(), Some(format!("http://{own}")), "200"),
        (local.as_str(), Some(format!("http://{local}")), "200"),
        (own.as_str(), Some("http://evil.example".to_owned()), "403"),
        ("evil.example", None, "403"),
        (
            "evil.example",
            Some("http://evil.example".to_owned()),
            "403",
        ),
    ] {
        let answer = raw(addr, render_request(host, origin.as_deref(), &body)).await;
        assert!(
            answer.starts_with(&format!("HTTP/1.1 {status}")),
            "Host {host}, Origin {origin:?}: {}",
            &answer[..answer.len().min(300)]
        );
    }
    // The page and the API alike.
    let answer = raw(
        addr,
        "GET / HTTP/1.1\r\nhost: evil.example\r\nconnection: close\r\n\r\n".into(),
    )
    .await;
    assert!(answer.starts_with("HTTP/1.1 403"), "{answer}");
    assert!(answer.contains("does not name this lab"), "{answer}");
    server.abort();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn issue_24_an_abandoned_render_is_cancelled() {
    let (addr, server, lab) = real_lab().await;
    // Heavy requests whose clients go away at once: their renders must stop, which gives the
    // turns back.
    let heavy = json!({"scene": "scenes/glass-sphere.toml",
                       "image": {"width": 1024, "height": 1024},
                       "shading": {"max_depth": 8}})
    .to_string();
    let request = render_request(&addr.to_string(), None, &heavy);
    for _ in 0..server::MAX_RENDERS {
        let request = request.clone();
        tokio::task::spawn_blocking(move || {
            use std::io::Write;
            let mut stream = std::net::TcpStream::connect(addr).unwrap();
            stream.write_all(request.as_bytes()).unwrap();
            std::thread::sleep(std::time::Duration::from_millis(100));
        })
        .await
        .unwrap();
    }
    let start = Instant::now();
    while lab.turns.available() < server::MAX_RENDERS {
        assert!(
            start.elapsed() < std::time::Duration::from_secs(5),
            "the abandoned renders still run after 5 s"
        );
        tokio::time::sleep(std::time::Duration::from_millis(10)).await;
    }
    let small = json!({"scene": PHONG_GRID, "image": {"width": 8, "height": 8}}).to_string();
    let answer = raw(addr, render_request(&addr.to_string(), None, &small)).await;
    assert!(answer.starts_with("HTTP/1.1 200"), "{answer}");
    server.abort();
}

#[tokio::test]
async fn issue_24_a_request_stays_within_the_lab_limits_whatever_the_scene() {
    // The user's own scene may be as big as the command line allows; what a request makes the
    // server do may not.
    let dir = std::env::temp_dir().join(format!("illum-lab-limits-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("big.toml");
    std::fs::write(
        &file,
        "[image]\nwidth = 4096\nheight = 2048\nsamples = 16\n\n[shading]\nmax_depth = 64\n\n\
         [material.m]\nkr = 0.5\n\n[[object]]\nkind = \"sphere\"\ncenter = [0, 0, -5]\n\
         radius = 1\nmaterial = \"m\"\n",
    )
    .unwrap();
    let lab = match Catalog::new(Some(&file), &dir) {
        Ok(c) => Lab::new(c),
        Err(f) => panic!("{f:?}"),
    };
    let id = format!("file:{}", file.display());
    let limits = illum::Limits::lab();
    let scene = scene_of(&lab, &json!({"scene": id})).await;
    assert_eq!((scene.image.width, scene.image.height), (1024, 512));
    assert_eq!(scene.image.samples, limits.max_samples);
    assert_eq!(scene.shading.max_depth, limits.max_depth);
    // A size the request names is checked, not clamped.
    let m = refused(
        &lab,
        "/api/render",
        &json!({"scene": id, "image": {"width": 2048}}),
        StatusCode::BAD_REQUEST,
    )
    .await;
    assert!(
        m.contains("expected at most 1024 pixels (the lab limit)"),
        "{m}"
    );
    let m = refused(
        &lab,
        "/api/render",
        &json!({"scene": id, "shading": {"max_depth": 9}}),
        StatusCode::BAD_REQUEST,
    )
    .await;
    assert!(m.contains("(the lab limit)"), "{m}");
    let small = json!({"scene": id, "image": {"width": 16, "height": 8}});
    let (rgba, _) = frame(&lab, &small).await;
    assert_eq!(rgba.len(), 16 * 8 * 4);
    std::fs::remove_dir_all(&dir).unwrap();
}

fn grade_path(state: &Json, format: &str) -> String {
    let s = state.to_string();
    let encoded: String = s
        .bytes()
        .map(|b| match b {
            b'A'..=b'Z' | b'a'..=b'z' | b'0'..=b'9' | b'-' | b'_' | b'.' => {
                char::from(b).to_string()
            }
            _ => format!("%{b:02X}"),
        })
        .collect();
    format!("/api/grade?format={format}&state={encoded}")
}

#[tokio::test]
async fn the_grade_endpoint_grades_an_upload_against_the_pages_state() {
    let lab = lab();
    let state = json!({"scene": PHONG_GRID, "image": {"width": 96, "height": 54}});
    // The lab's own picture matches.
    let (status, _, png) = post_json(&lab, "/api/render?format=png", &state).await;
    assert_eq!(status, StatusCode::OK);
    let (status, _, body) = send(&lab, post(&grade_path(&state, "json"), png.clone())).await;
    assert_eq!(status, StatusCode::OK, "{}", String::from_utf8_lossy(&body));
    let report: Json = serde_json::from_slice(&body).unwrap();
    assert_eq!(report["verdict"], "match");
    // Flipped upside down (as a PPM), it does not, and the grader says why.
    let scene = scene_of(&lab, &state).await;
    let rgb = illum::render(&scene).to_rgb8(scene.image.encoding);
    let mut ppm = b"P6\n96 54\n255\n".to_vec();
    for row in rgb.chunks(96 * 3).rev() {
        ppm.extend_from_slice(row);
    }
    let (status, _, body) = send(&lab, post(&grade_path(&state, "text"), ppm)).await;
    assert_eq!(status, StatusCode::OK);
    let text = String::from_utf8(body).unwrap();
    assert!(text.contains("1. image-flipped-y"), "{text}");
    // An image of another size is a 400 that says so.
    let other = json!({"scene": PHONG_GRID, "image": {"width": 48, "height": 27}});
    let (status, _, body) = send(&lab, post(&grade_path(&other, "json"), png)).await;
    assert_eq!(status, StatusCode::BAD_REQUEST);
    let m: Json = serde_json::from_slice(&body).unwrap();
    let m = m["error"].as_str().unwrap();
    assert!(
        m.contains("is 96×54 pixels, but the scene renders 48×27"),
        "{m}"
    );
    // Over 8 MiB, declared or sent, is a 413.
    let big = vec![0u8; MAX_GRADE_IMAGE + 1];
    let (status, _, _) = send(&lab, post(&grade_path(&state, "json"), big)).await;
    assert_eq!(status, StatusCode::PAYLOAD_TOO_LARGE);
    // No state, or a state the lab refuses, is a 400.
    let (status, _, _) = send(&lab, post("/api/grade", vec![0u8; 4])).await;
    assert_eq!(status, StatusCode::BAD_REQUEST);
    let bad = json!({"scene": PHONG_GRID, "image": {"width": 5000}});
    let (status, _, _) = send(&lab, post(&grade_path(&bad, "json"), vec![0u8; 4])).await;
    assert_eq!(status, StatusCode::BAD_REQUEST);
}

/// A scene with maps lists them for the page's Textures menu, and switching them off (or
/// keeping one alone) changes the frame; the texture-free scenes list none.
#[tokio::test]
async fn textures_can_be_switched_off_and_shown_alone() {
    let lab = lab();
    let d = describe(&lab, "scenes/textures-bump-normal.toml").await;
    assert_eq!(d["maps"], json!(["bump", "norm"]));
    assert_eq!(d["shading"]["textures"], json!("on"));
    assert_eq!(d["shading"]["texture_filter"], json!("trilinear"));
    assert_eq!(describe(&lab, PHONG_GRID).await["maps"], json!([]));
    let frame_with = |textures: &str| {
        let body = json!({"scene": "scenes/textures-bump-normal.toml",
                          "image": {"width": 96, "height": 36},
                          "shading": {"textures": textures}});
        let lab = lab.clone();
        async move { frame(&lab, &body).await.0 }
    };
    let (on, off, norm) = (
        frame_with("on").await,
        frame_with("off").await,
        frame_with("norm").await,
    );
    assert!(on != off && norm != off && norm != on);
    // Off is the scene with every map removed, byte for byte.
    let body = json!({"scene": "scenes/textures-bump-normal.toml",
                      "image": {"width": 96, "height": 36},
                      "shading": {"textures": "off"}});
    let mut plain = scene_of(&lab, &body).await;
    for m in &mut plain.materials {
        m.maps = None;
    }
    assert!(rgb_of(&off) == illum::render(&plain).to_rgb8(plain.image.encoding));
    // A name that is not a map is refused with the scene format's own message.
    let body =
        json!({"scene": "scenes/textures-bump-normal.toml", "shading": {"textures": "map_xx"}});
    let (status, _, bytes) = post_json(&lab, "/api/render", &body).await;
    assert_eq!(status, StatusCode::BAD_REQUEST);
    assert!(String::from_utf8_lossy(&bytes).contains("shading.textures"));
}
