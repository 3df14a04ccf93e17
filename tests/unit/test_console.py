"""The console's bus-free parts: boxes projected into the image, labels kept with their
boxes, the page's images, the address, the token gate, and binding a port in use."""

from __future__ import annotations

import asyncio
import io
import json

import numpy as np
import pytest
from PIL import Image

from bus_schema.vision import CameraInfo
from services.console import images
from services.console.overlay import Label, Labeller, box_corners, overlay, project
from services.console.web import COOKIE, TokenGate, bind, is_loopback, make_token, parse_listen

INTRINSICS = CameraInfo(fx=580.0, fy=580.0, cx=319.5, cy=239.5, width=640, height=480)


def camera_looking_along_x() -> np.ndarray:
    """Camera at the origin, optical z along robot x, optical x along robot -y, optical y
    along robot -z (a camera facing +x, upright)."""
    rotation = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])  # cam->robot
    matrix = np.eye(4)
    matrix[:3, :3] = rotation
    return matrix


def test_box_corners_are_the_oriented_box():
    corners = box_corners([1.0, 2.0, 0.5, np.pi / 2, 0.2, 0.1, 0.4])
    assert corners.shape == (8, 3)
    assert np.allclose(corners.mean(axis=0), [1.0, 2.0, 0.5])
    assert np.allclose(sorted(set(np.round(corners[:, 2], 6))), [0.3, 0.7])
    # theta = 90 degrees: dim_x (0.2) lies along y
    assert np.ptp(corners[:, 1]) == pytest.approx(0.2) and np.ptp(corners[:, 0]) == pytest.approx(
        0.1
    )


def test_projection_puts_a_point_ahead_at_the_centre_and_left_right_as_a_pinhole():
    camera = camera_looking_along_x()
    pixels = project(
        np.array([[2.0, 0.0, 0.0], [2.0, 0.5, 0.0], [2.0, 0.0, 0.5]]), camera, INTRINSICS
    )
    assert np.allclose(pixels[0], [319.5, 239.5])
    assert pixels[1][0] == pytest.approx(319.5 - 580 * 0.25)  # robot +y: the image's left
    assert pixels[2][1] == pytest.approx(239.5 - 580 * 0.25)  # up: the image's top
    assert project(np.array([[-1.0, 0.0, 0.0]]), camera, INTRINSICS) is None  # behind


def test_labels_follow_their_track_and_find_a_new_track_nearby():
    labeller = Labeller()
    labeller.update([
        Label(number=1, noun="box", confidence=0.9, track=7, box=[1.0, 0.0, 0, 0, 0.1, 0.1, 0.1]),
        Label(number=2, noun="ball", confidence=0.8, track=8, box=[1.0, 0.3, 0, 0, 0.1, 0.1, 0.1]),
    ])  # fmt: skip
    moved = labeller.assign([(7, [1.0, 0.2, 0, 0, 0, 0, 0]), (9, [1.0, 0.31, 0, 0, 0, 0, 0])])
    assert moved[7].number == 1  # its track: the label moves with it (a push)
    assert moved[9].number == 2  # a new track 1 cm from where 2 was seen
    assert labeller.assign([(9, [1.0, 0.5, 0, 0, 0, 0, 0])])[9].number == 2  # remembered
    far = labeller.assign([(10, [0.0, 0.0, 0, 0, 0, 0, 0])])
    assert far == {}  # nothing near: no label (drawn as "?")
    drawn = overlay([(10, [2.0, 0.0, 0.0, 0.0, 0.1, 0.1, 0.1])], far, camera_looking_along_x(),
                    INTRINSICS)  # fmt: skip
    assert drawn[0]["number"] == -1 and drawn[0]["text"].startswith("?")
    assert len(drawn[0]["corners"]) == 8 and 300 < drawn[0]["u"] < 340
    assert overlay([(10, [2.0, 0, 0, 0, 0.1, 0.1, 0.1])], far, None, None)[0]["corners"] == []


def test_label_text_names_the_number_noun_and_confidence():
    assert Label(number=3, noun="ball", confidence=0.924).text() == "3 ball 92 %"
    assert Label(number=3, noun="", confidence=0.0).text() == "3"


def test_images_are_jpeg_and_depth_in_false_colour():
    rgb = np.zeros((48, 64, 3), np.uint8)
    rgb[:, 32:] = (200, 40, 10)
    decoded = np.array(Image.open(io.BytesIO(images.jpeg(rgb))))
    assert decoded.shape == (48, 64, 3)
    assert np.abs(decoded[:, 40:].astype(int) - (200, 40, 10)).max() < 20
    depth = np.array([[0, 600, 1900]], np.uint16)
    colour = images.depth_colour(depth)
    assert colour[0, 0].tolist() == [0, 0, 0]  # no reading: black
    assert colour[0, 1].tolist() != colour[0, 2].tolist()  # near and far differ


def test_the_address_and_when_a_token_is_asked():
    assert parse_listen("127.0.0.1:8750") == ("127.0.0.1", 8750)
    assert parse_listen("[::1]:0") == ("::1", 0)
    for bad in ("8750", "host:", ":80", "127.0.0.1:99999", "127.0.0.1:http"):
        with pytest.raises(ValueError, match="AFFORD_CONSOLE_LISTEN"):
            parse_listen(bad)
    assert is_loopback("127.0.0.1") and is_loopback("::1") and is_loopback("localhost")
    assert not is_loopback("0.0.0.0") and not is_loopback("192.168.1.5")
    assert make_token("127.0.0.1", "") == ""  # loopback: none asked
    assert len(make_token("0.0.0.0", "")) >= 20  # beyond: a fresh one
    assert make_token("0.0.0.0", "mine") == "mine" == make_token("127.0.0.1", "mine")


def test_a_port_in_use_gives_the_next_one_or_a_clear_error():
    taken = bind("127.0.0.1", 0, 0)
    port = taken.getsockname()[1]
    try:
        with pytest.raises(RuntimeError, match=f"tried ports {port}"):
            bind("127.0.0.1", port, 0)
        try:
            other = bind("127.0.0.1", port, 5)
        except RuntimeError:  # the next five were all taken too (another process): rare
            pytest.fail("no free port among the next five")
        assert other.getsockname()[1] != port
        other.close()
    finally:
        taken.close()


def run_gate(token: str, path: str, query: str = "", headers=()) -> tuple[int, dict, bytes]:
    """One HTTP request through the token gate to an app that answers 200 "in"."""

    async def inner(scope, receive, send):
        await send({"type": "http.response.start", "status": 200, "headers": []})
        await send({"type": "http.response.body", "body": b"in"})

    sent: list[dict] = []

    async def send(message):
        sent.append(message)

    async def receive():
        return {"type": "http.request", "body": b""}

    scope = {"type": "http", "path": path, "query_string": query.encode(), "headers": list(headers),
             "method": "GET"}  # fmt: skip
    asyncio.run(TokenGate(inner, token)(scope, receive, send))
    start = sent[0]
    head = {k.decode(): v.decode() for k, v in start.get("headers", [])}
    return start["status"], head, b"".join(m.get("body", b"") for m in sent[1:])


def test_the_token_gate():
    assert run_gate("", "/")[0] == 200  # no token: everything passes
    status, _, body = run_gate("t0k", "/api/ask")
    assert status == 401 and json.loads(body)["code"] == "token_required"
    status, _, body = run_gate("t0k", "/")
    assert status == 401 and b"token_required" in body
    assert run_gate("t0k", "/", "token=wrong")[0] == 401
    status, head, body = run_gate("t0k", "/", "token=t0k")
    assert status == 200 and body == b"in" and head["set-cookie"].startswith(f"{COOKIE}=t0k")
    assert run_gate("t0k", "/api/ask", headers=[(b"cookie", f"{COOKIE}=t0k".encode())])[0] == 200
    assert run_gate("t0k", "/api/ask", headers=[(b"x-console-token", b"t0k")])[0] == 200
