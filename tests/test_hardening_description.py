"""Hostile and malformed vehicle files (issue 11, description layer).

One test per finding of the issue: each failed on the loader before the fix. A file either
loads whole, exactly as written, or is refused with a ``VehicleFormatError`` that names the
file, the element and the value and says what would be right. The property-based tests at the
end mutate the helpers' quadrotor and the bundled URDFs about 3 000 times (seeded) and check
exactly that.
"""
from __future__ import annotations

import re
import time
from pathlib import Path

import numpy as np
import pytest

import mavpin
from mavpin import VehicleFormatError
from test_description_helpers import NS, quad_urdf, tilt_urdf, write

ANALYTIC = '<mavpin:analytic CL0="0.1" CD0="0.03" oswald="0.8"/>'
TABLE_HEADER = "alpha,CL,CD,CY,Cl,Cm,Cn"
TABLE_ROWS = "-0.2,-0.4,0.06,0,0,0.02,0\n0,0,0.02,0,0,0,0\n0.2,0.4,0.06,0,0,-0.02,0\n"


def load_error(path) -> VehicleFormatError:
    with pytest.raises(VehicleFormatError) as info:
        mavpin.load_vehicle(path)
    return info.value


def bad(tmp_path, text: str, name: str = "bad.urdf") -> str:
    """Write ``text``, load it, return the message (which must start with the file name)."""
    err = load_error(write(tmp_path, text, name))
    assert str(err).startswith(name), str(err)
    return str(err)


def replaced(old: str, new: str, text: str | None = None) -> str:
    text = quad_urdf() if text is None else text
    assert old in text, old
    return text.replace(old, new, 1)


def plain_quad() -> str:
    """The quad of the helpers without its mavpin elements (for sidecar tests)."""
    return "\n".join(line for line in quad_urdf().splitlines() if not line.strip().startswith("<mavpin:"))


SIDECAR_ROTORS = "".join(
    f'[[rotor]]\nname = "rotor{i}"\njoint = "rotor{i}_joint"\nspin = 1\ndirection = {1 - 2 * (i % 2)}\n'
    f"k_thrust = 3.8e-6\nk_drag = 2.2e-8\nspeed_max = 1000\n" for i in range(4))


def sidecar(tmp_path, body: str, name: str = "side.toml"):
    (tmp_path / "plain.urdf").write_text(plain_quad())
    path = tmp_path / name
    path.write_text('urdf = "plain.urdf"\n' + body)
    return path


# --- 1. one number grammar ------------------------------------------------------------------
@pytest.mark.parametrize("old, new, element, value", [
    ('<mass value="1.0"/>', '<mass value="1_0"/>', '<link name="base_link"> <mass>', 'value="1_0"'),
    ('iyy="0.01"', 'iyy="0.0_1"', '<link name="base_link"> <inertia>', 'iyy="0.0_1"'),
    ('<mass value="1.0"/>', '<mass value="\u0661"/>', '<link name="base_link"> <mass>', 'value="\u0661"'),
    ('<mass value="1.0"/>', '<mass value="\uff11.0"/>', '<link name="base_link"> <mass>', 'value="\uff11.0"'),
    ('<mass value="0.01"/>', '<mass value="0.\u0660\u0661"/>', '<link name="rotor0_link"> <mass>', 'value="0.\u0660\u0661"'),
    ('<origin xyz="0.2 0 0.02"', '<origin xyz="0 0 1_0"', '<joint name="rotor0_joint"> <origin>', 'xyz="0 0 1_0"'),
    ('<axis xyz="0 0 1"/>', '<axis xyz="0 0 \uff11"/>', '<joint name="rotor0_joint"> <axis>', 'xyz="0 0 \uff11"'),
    ('speed_max="1000"', 'speed_max="1_000"', '<mavpin:rotor name="rotor0">', 'speed_max="1_000"'),
    ('k_thrust="3.8e-6"', 'k_thrust="\u0663.8e-6"', '<mavpin:rotor name="rotor0">', 'k_thrust="\u0663.8e-6"'),
    ('air_density="1.2"', 'air_density="0x1p0"', "<mavpin:vehicle>", 'air_density="0x1p0"'),
])
def test_numbers_follow_the_urdf_grammar(tmp_path, old, new, element, value):
    """Python's float() reads 1_0, Arabic-Indic and full-width digits; urdfdom does not (Pinocchio
    built the model with that mass set to 0, exit 0). Refused, naming element and value."""
    msg = bad(tmp_path, replaced(old, new))
    assert element in msg and value in msg, msg
    assert "ASCII" in msg and "'_'" in msg, msg  # says what is allowed
    assert "moves no mass" not in msg and "not a valid URDF" not in msg


def test_numbers_of_visual_geometry_follow_the_grammar(tmp_path):
    """Numbers only urdfdom reads (visual geometry) are checked too: no bare "not a valid URDF model"."""
    text = replaced('<link name="base_link">', '<link name="base_link"><visual><geometry>'
                    '<box size="0.1 0.1 0_1"/></geometry></visual>')
    msg = bad(tmp_path, text)
    assert '<link name="base_link"> <box>' in msg and 'size="0.1 0.1 0_1"' in msg and "ASCII" in msg


def test_table_numbers_follow_the_grammar(tmp_path):
    (tmp_path / "t.csv").write_text(f"{TABLE_HEADER}\n-0.2,-0.4,0.06,0,0,0.02,0\n0,0,0.0_2,0,0,0,0\n")
    msg = table_vehicle(tmp_path, "t.csv")
    assert "t.csv:3: row 3: column CD (cell 3) is not a finite number" in msg and "ASCII" in msg


# --- 2. namespaces ------------------------------------------------------------------------
def test_rotor_elements_without_namespace_are_refused(tmp_path):
    """``<rotor ...>`` without the prefix dropped all four rotors silently (a 0-rotor vehicle)."""
    text = quad_urdf().replace("<mavpin:", "<")
    msg = bad(tmp_path, text)
    assert '<rotor name="rotor0">' in msg and "no namespace" in msg and f'xmlns:mavpin="{NS}"' in msg


@pytest.mark.parametrize("uri", [NS + "/", NS.upper(), NS.replace("https", "http"),
                                 NS.replace("/1", "/2"), "https://mavpin.readthedocs.io/"])
def test_near_miss_namespace_is_refused(tmp_path, uri):
    """Under another prefix and a URI that is nearly mavpin's, the rotors were silently ignored."""
    text = quad_urdf().replace("mavpin:", "mp:").replace("xmlns:mavpin", "xmlns:mp").replace(NS, uri)
    msg = bad(tmp_path, text)
    assert '<mp:rotor name="rotor0">' in msg and f'"{uri}"' in msg and f'"{NS}" exactly' in msg


def test_foreign_namespaces_are_still_left_alone(tmp_path):
    text = replaced("<robot ", '<robot xmlns:gz="http://gazebosim.org/schema" ').replace(
        "\n</robot>", '\n<gz:plugin name="x"><gz:rotor name="r"/></gz:plugin>\n</robot>')
    assert mavpin.load_vehicle(write(tmp_path, text)).n_rotors == 4
    msg = bad(tmp_path, quad_urdf(extra='<mavpin:propeller name="p"/>'))  # unknown mavpin element
    assert '<mavpin:propeller name="p">' in msg and "unknown mavpin element" in msg


# --- 3. TOML ----------------------------------------------------------------------------
def test_sidecar_loads(tmp_path):
    assert mavpin.load_vehicle(sidecar(tmp_path, SIDECAR_ROTORS)).n_rotors == 4


def test_toml_string_is_not_a_number(tmp_path):
    path = sidecar(tmp_path, SIDECAR_ROTORS.replace("speed_max = 1000", 'speed_max = "1000"', 1))
    msg = str(load_error(path))
    assert msg.startswith("side.toml:") and '[[rotor]] #1 name="rotor0"' in msg
    assert 'key speed_max = "1000" is a string; it must be a number' in msg
    path = sidecar(tmp_path, SIDECAR_ROTORS.replace("spin = 1", 'spin = "1"', 1))
    assert 'key spin = "1" is a string; it must be 1 or -1' in str(load_error(path))
    path = sidecar(tmp_path, SIDECAR_ROTORS.replace('name = "rotor0"', "name = 7", 1))
    assert "key name = 7 must be a string" in str(load_error(path))


@pytest.mark.parametrize("depth", [8, 5000])
def test_deeply_nested_toml(tmp_path, depth):
    """5000 nested arrays ended in a RecursionError traceback."""
    path = sidecar(tmp_path, "[vehicle]\ngravity = " + "[" * depth + "1" + "]" * depth + "\n")
    msg = str(load_error(path))
    assert msg.startswith("side.toml: ") and "nested" in msg and "at most 4" in msg


# --- 4. table files -------------------------------------------------------------------------
def table_vehicle(tmp_path, file: str, name: str = "t.urdf") -> str:
    """Load a vehicle whose wing uses table ``file``; the message names the vehicle file (a bad
    reference) or the table file (a bad table)."""
    err = load_error(write(tmp_path, replaced(ANALYTIC, f'<mavpin:table file="{file}"/>', tilt_urdf()), name))
    assert str(err).startswith((name, file.rsplit("/", 1)[-1])), str(err)
    return str(err)


def test_table_paths_stay_in_the_vehicle_folder(tmp_path):
    outside = tmp_path / "secret.csv"
    outside.write_text("TOP-SECRET-ROW\n" + TABLE_ROWS)
    folder = tmp_path / "vehicle"
    folder.mkdir()
    for file, why in ((str(outside), "is an absolute path"), ("../secret.csv", "leaves the folder"),
                      ("/etc/passwd", "is an absolute path"), ("/proc/self/environ", "is an absolute path"),
                      ("sub/../../secret.csv", "leaves the folder")):
        msg = table_vehicle(folder, file)
        assert f'<mavpin:table file="{file}">' in msg and why in msg and "inside its folder" in msg, msg
        assert "TOP-SECRET" not in msg and "root:" not in msg and "PATH=" not in msg
    (folder / "link.csv").symlink_to(outside)
    msg = table_vehicle(folder, "link.csv")
    assert "symbolic link" in msg and "TOP-SECRET" not in msg
    (folder / "side.toml").write_text(
        'urdf = "plain.urdf"\n[[wing]]\nname = "w"\nlink = "base_link"\narea = 0.1\nchord = 0.1\n'
        'table = { file = "../secret.csv" }\n')
    (folder / "plain.urdf").write_text(plain_quad())
    msg = str(load_error(folder / "side.toml"))
    assert re.match(r'side\.toml:\d+: \[\[wing\]\] #1 name="w" table: key file = "\.\./secret\.csv" leaves '
                    "the folder", msg), msg


@pytest.mark.parametrize("content", [
    "root:x:0:0:root:/root:/bin/bash\ndaemon:x:1:1:daemon:/usr/sbin:/usr/sbin/nologin\n",
    "PATH=/usr/bin\x00HOME=/root\x00SECRET_TOKEN=abc123\x00",
    f"{TABLE_HEADER}\n0,0,0.02,0,0,0,0\n0.1,SECRET_TOKEN=abc123,0,0,0,0,0\n",
    f"alpha,CL,CD,CY,Cl,Cm,SECRET_TOKEN\n{TABLE_ROWS}",
])
def test_table_errors_never_echo_the_file(tmp_path, content):
    (tmp_path / "t.csv").write_text(content)
    msg = table_vehicle(tmp_path, "t.csv")
    for secret in ("root:x", "daemon", "/bin/bash", "PATH", "HOME", "SECRET", "abc123"):
        assert secret not in msg, msg
    assert "t.csv" in msg


def test_table_encoding_bom_and_duplicates(tmp_path):
    (tmp_path / "latin.csv").write_bytes(f"# r\xe9sum\xe9\n{TABLE_HEADER}\n{TABLE_ROWS}".encode("latin-1"))
    msg = table_vehicle(tmp_path, "latin.csv")
    assert msg.startswith("latin.csv: ") and "not UTF-8 text (byte 0xe9 at offset 3)" in msg
    (tmp_path / "bom.csv").write_bytes(b"\xef\xbb\xbf" + f"{TABLE_HEADER}\n{TABLE_ROWS}".encode())
    text = replaced(ANALYTIC, '<mavpin:table file="bom.csv"/>', tilt_urdf())
    (wing,) = mavpin.load_vehicle(write(tmp_path, text, "bom.urdf")).wings
    np.testing.assert_array_equal(wing.aero.alpha, [-0.2, 0.0, 0.2])
    (tmp_path / "dup.csv").write_text(f"alpha,CL,CD,CY,Cl,Cm,Cn,CL\n{TABLE_ROWS}")
    msg = table_vehicle(tmp_path, "dup.csv")
    assert "column CL appears 2 times (cells 2, 8)" in msg and "none" not in msg


def test_table_file_size_is_bounded(tmp_path):
    from mavpin.description.limits import MAX_TABLE_BYTES

    row = "0.1,0.2,0.02,0,0,0,0\n"
    (tmp_path / "big.csv").write_text(TABLE_HEADER + "\n" + row * (MAX_TABLE_BYTES // len(row) + 1))
    msg = table_vehicle(tmp_path, "big.csv")
    assert '<mavpin:table file="big.csv">' in msg and "larger than 4 MiB" in msg


# --- 5. control characters ----------------------------------------------------------------
def test_control_characters_are_escaped_in_messages(tmp_path):
    path = sidecar(tmp_path, SIDECAR_ROTORS.replace('joint = "rotor0_joint"',
                                                    'joint = "\\u001b[2J\\u0007rotor0_joint"', 1))
    msg = str(load_error(path))
    assert "\x1b" not in msg and "\x07" not in msg and "\\x1b[2J\\x07rotor0_joint" in msg, msg
    # XML 1.0 allows DEL and the C1 controls (U+009B is the 8-bit CSI of terminals)
    text = replaced('<link name="rotor3_link">', '<link name="rotor3\x9b31m\x7f_link">')
    msg = bad(tmp_path, text.replace('<child link="rotor3_link"/>', '<child link="rotor3_link "/>'))
    assert "\x9b" not in msg and "\x7f" not in msg and "rotor3\\x9b31m\\x7f_link" in msg, msg


def test_urdfdom_complaints_are_reported_not_printed_raw(tmp_path, capfd):
    """urdfdom logged "Could not parse visual element" to the terminal itself (names raw) and the
    vehicle loaded without it; now the load is refused with urdfdom's words, escaped."""
    text = quad_urdf().replace("rotor1_link", "rotor1\x9b_link").replace(
        '<link name="rotor1\x9b_link">', '<link name="rotor1\x9b_link"><visual><geometry><mesh/></geometry></visual>')
    msg = bad(tmp_path, text)
    assert re.match(r'bad\.urdf:\d+: <link name="rotor1\\x9b_link">: urdfdom, Pinocchio\'s URDF reader, cannot read '
                    r"the URDF: Mesh must contain a filename attribute", msg), msg
    out, err = capfd.readouterr()
    assert "\x9b" not in out + err and "Mesh must contain" not in err


# --- 6. sizes -------------------------------------------------------------------------------
def star_urdf(n_links: int) -> str:
    links = "".join(f'<link name="l{i}"/>' for i in range(n_links))
    joints = "".join(f'<joint name="j{i}" type="fixed"><parent link="l0"/><child link="l{i}"/></joint>'
                     for i in range(1, n_links))
    return f'<robot name="big" xmlns:mavpin="{NS}">{links}{joints}</robot>'


def test_a_huge_urdf_is_refused_quickly(tmp_path):
    path = write(tmp_path, star_urdf(20000), "big.urdf")
    start = time.perf_counter()
    msg = str(load_error(path))
    assert time.perf_counter() - start < 2.0
    assert msg.startswith("big.urdf:1: <robot>: ") and "20000 <link> elements" in msg and "at most 1000" in msg


def test_the_reachability_walk_is_linear(monkeypatch):
    """Below the bound as above it: reading a 20 000-link tree took 19.5 s (quadratic walk)."""
    from mavpin.description import urdf_tree
    from mavpin.description.xml_extension import parse_xml

    monkeypatch.setattr(urdf_tree, "MAX_LINKS", 10**6, raising=False)

    def best_time(n):  # the fastest of 3 reads: robust to a loaded machine
        root = parse_xml(star_urdf(n), None)
        times = []
        for _ in range(3):
            start = time.perf_counter()
            tree = urdf_tree.read_urdf_tree(root, None)
            times.append(time.perf_counter() - start)
        assert len(tree.links) == n
        return min(times)

    # 4x the links: 4x the time for a linear walk, 16x for the quadratic one it replaced
    assert best_time(16000) / best_time(4000) < 8.0


def test_deep_xml_nesting_is_refused(tmp_path):
    text = replaced('<link name="base_link">', '<link name="base_link">' + "<a>" * 300 + "</a>" * 300)
    msg = bad(tmp_path, text)
    assert "malformed XML: elements nest 256 or more levels deep" in msg and "XML_PARSE_HUGE" not in msg


def test_urdf_file_size_is_bounded(tmp_path):
    from mavpin.description.limits import MAX_URDF_BYTES

    text = quad_urdf(extra="<!--" + "x" * MAX_URDF_BYTES + "-->")
    msg = str(load_error(write(tmp_path, text, "huge.urdf")))
    assert msg.startswith("huge.urdf: ") and "larger than 16 MiB" in msg


# --- 7. wording and blame -------------------------------------------------------------------
def test_absurd_magnitudes_blame_the_right_element(tmp_path):
    msg = bad(tmp_path, replaced('<origin xyz="0.2 0 0.02"', '<origin xyz="1e300 0 0.02"'))
    assert '<joint name="rotor0_joint"> <origin>' in msg and 'xyz="1e300 0 0.02"' in msg
    assert "within ±1000 m" in msg and "base_link" not in msg
    msg = bad(tmp_path, replaced('xyz="-0.3 0 0.02"', 'xyz="-1e300 0 0.02"', tilt_urdf()))
    assert '<mavpin:rotor name="fixed">' in msg and "within ±1000 m" in msg
    msg = bad(tmp_path, replaced('speed_max="1000"', 'speed_max="1e308"'))
    assert '<mavpin:rotor name="rotor0">' in msg and 'speed_max="1e308"' in msg and "within ±100000 rad/s" in msg


def test_tiny_mass_is_below_a_stated_minimum(tmp_path):
    msg = bad(tmp_path, replaced('<mass value="1.0"/>', '<mass value="1e-300"/>'))
    assert '<link name="base_link"> <mass>' in msg and 'value="1e-300"' in msg
    assert "below the smallest mass" in msg and "1e-09 kg" in msg and "non-positive" not in msg
    assert "must be positive" not in msg


# --- 8. valid files that were refused -------------------------------------------------------
def test_entity_in_a_comment_is_not_a_declaration(tmp_path):
    text = replaced("<robot ", "<!-- no <!ENTITY or <!DOCTYPE here -->\n<robot ")
    assert mavpin.load_vehicle(write(tmp_path, text)).n_rotors == 4
    text = replaced("<robot ", '<!DOCTYPE robot [<!ENTITY x "1">]>\n<!-- <!ENTITY -->\n<robot ')
    msg = bad(tmp_path, text)
    assert "<!ENTITY>" in msg and "not allowed" in msg and msg.startswith("bad.urdf:2: ")


@pytest.mark.parametrize("encoding, declare, bom", [
    ("latin-1", "ISO-8859-1", b""), ("utf-16-le", "UTF-16", b"\xff\xfe"), ("utf-16-be", None, b"\xfe\xff"),
    ("utf-16-le", "UTF-16", b""), ("utf-8", "utf-8", b"\xef\xbb\xbf"), ("cp1252", "windows-1252", b""),
])
def test_declared_encodings_are_decoded(tmp_path, encoding, declare, bom):
    text = replaced('name="test_quad"', 'name="test_quad_\xe9"')
    decl = f'<?xml version="1.0" encoding="{declare}"?>' if declare else '<?xml version="1.0"?>'
    path = tmp_path / "enc.urdf"
    path.write_bytes(bom + text.replace('<?xml version="1.0"?>', decl).encode(encoding))
    v = mavpin.load_vehicle(path)
    assert v.n_rotors == 4 and v.model.name == "test_quad_\xe9"


@pytest.mark.parametrize("data, found", [
    (quad_urdf().replace('name="test_quad"', 'name="t\xe9"').encode("latin-1"), "enc.urdf:2: the file is not valid UTF-8 text (no encoding declared): byte 0xe9"),
    (quad_urdf().replace('version="1.0"?>', 'version="1.0" encoding="klingon"?>').encode(), 'unknown encoding "klingon"'),
    (b"\xff\xfe" + quad_urdf().replace('version="1.0"?>', 'version="1.0" encoding="latin-1"?>').encode("utf-16-le"),
     'UTF-16-LE (byte-order mark or first bytes) but its XML declaration says encoding="latin-1"'),
    (quad_urdf().replace('version="1.0"?>', 'version="1.0" encoding="UTF-16"?>').encode(),
     'says encoding="UTF-16" but the file is written in a one-byte encoding'),
    (quad_urdf().replace('version="1.0"?>', 'version="1.0" encoding="rot13"?>').encode(), 'unknown encoding "rot13"'),
])
def test_undecodable_files_name_the_encoding(tmp_path, data, found):
    path = tmp_path / "enc.urdf"
    path.write_bytes(data)
    msg = str(load_error(path))
    assert msg.startswith("enc.urdf") and found in msg and "UTF-8 unless" in msg, msg


# --- 9. property-based fuzzing ----------------------------------------------------------------
# hypothesis mutates the small quadrotor of the helpers and the bundled URDFs (attribute values,
# numbers, element names, namespaces, encodings, structure) and checks every load: either a VehicleFormatError
# that names the file and locates the problem (element, or line for malformed XML), or a vehicle
# whose Pinocchio model has exactly the masses, inertias, joints and rotors the file states,
# read independently here with the standard library's XML parser and Python's float().
import xml.etree.ElementTree as ET  # noqa: E402

import pinocchio as pin  # noqa: E402
from hypothesis import HealthCheck, event, given, settings  # noqa: E402
from hypothesis.control import currently_in_test_context  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from mavpin.description.errors import printable  # noqa: E402

FUZZ = settings(derandomize=True, database=None, deadline=None, print_blob=False,
                suppress_health_check=list(HealthCheck))
LOAD_SECONDS = 2.0
BASE = quad_urdf()

_ATTR = re.compile(r'(?<=\s)([\w:]+)="([^"]*)"')
_TAG = re.compile(r"<(/?)([A-Za-z_][\w:.-]*)")
_ODD_NUMBERS = ["1_0", "0.0_1", "\u0661", "\uff11", "\u0663.5", "1e300", "-1e300", "1e-300", "1e308",
                "1e400", "nan", "NaN", "inf", "-inf", "", " ", "1 ", " 1", "0x10", "1,5", "1e", ".",
                "-0", "+1", "2e-320", "1.", ".5", "1E+02", "0 0", "0 0 0 0", "1\u00a00 0", "\u202e1",
                "\x7f", "\x9b", "1e-9", "0", "-1"]
_NAMES = st.sampled_from(["base_link", "rotor0_link", "rotor1_joint", "rotor9", "", " ", "a b",
                          "rotor0", "\x7fx", "\x9b2J", "r\u00e9"])
_TEXT = st.text(st.characters(blacklist_categories=("Cs",)), max_size=12)


def _number_text(draw) -> str:
    kind = draw(st.integers(0, 3))
    if kind == 0:
        return draw(st.sampled_from(_ODD_NUMBERS))
    if kind == 1:
        x = draw(st.floats(allow_nan=True, allow_infinity=True, width=64))
        return draw(st.sampled_from([repr, "{:g}".format, "{:.3e}".format]))(x)
    if kind == 2:
        xs = draw(st.lists(st.floats(-10, 10, allow_nan=False), min_size=1, max_size=4))
        return " ".join(f"{x:g}" for x in xs)
    return str(draw(st.integers(-3, 2000)))


@st.composite
def attribute_mutation(draw, text: str) -> str:
    matches = list(_ATTR.finditer(text))
    if not matches:
        return text
    m = matches[draw(st.integers(0, len(matches) - 1))]
    choice = draw(st.integers(0, 4))
    value = (_number_text(draw) if choice <= 1 else draw(_NAMES) if choice == 2 else draw(_TEXT)
             if choice == 3 else m.group(2).upper())
    if draw(st.booleans()) and choice == 4:  # rename the attribute instead
        return text[:m.start()] + draw(st.sampled_from(["x" + m.group(1), m.group(1).upper(), "mavpin:" + m.group(1)])) \
            + text[m.start() + len(m.group(1)):]
    return text[:m.start(2)] + value + text[m.end(2):]


@st.composite
def element_mutation(draw, text: str) -> str:
    matches = list(_TAG.finditer(text))
    if not matches:
        return text
    m = matches[draw(st.integers(0, len(matches) - 1))]
    name = m.group(2)
    local = name.split(":")[-1]
    new = draw(st.sampled_from([local, "mavpin:" + local, "mp:" + local, name.upper(), name + "s",
                                "mavpin:rotor", "mavpin:wing", "link", "joint", "inertial", "origin",
                                "mavpin:vehicle", "mavpin:body_drag", "rotor", "x:" + local]))
    if draw(st.booleans()):  # rename every occurrence (opening and closing tags stay paired)
        return re.sub(r"<(/?)" + re.escape(name) + r"(?=[\s/>])", lambda k: f"<{k.group(1)}{new}", text)
    return text[:m.start(2)] + new + text[m.end(2):]


@st.composite
def namespace_mutation(draw, text: str) -> str:
    uri = draw(st.sampled_from([NS + "/", NS.upper(), NS.replace("https", "http"), NS.replace("/1", "/2"),
                                "", "urn:mavpin", "http://example.com/ns", NS + " ", NS]))
    how = draw(st.integers(0, 3))
    if how == 0:
        return text.replace(f'"{NS}"', f'"{uri}"')
    if how == 1:
        return text.replace(f' xmlns:mavpin="{NS}"', "")
    if how == 2:  # another prefix for the same or another URI
        return text.replace("mavpin:", "mp:").replace("xmlns:mp", "xmlns:mp").replace(
            f'xmlns:mavpin="{NS}"', f'xmlns:mp="{uri}"')
    return text.replace("<robot ", f'<robot xmlns="{uri}" ') if uri else text


_SNIPPETS = [
    '<mavpin:rotor name="extra" link="base_link" spin="1" k_thrust="1e-6" k_drag="1e-8" speed_max="500"/>',
    '<mavpin:rotor name="rotor0" link="base_link" spin="1" k_thrust="1e-6" k_drag="1e-8" speed_max="500"/>',
    '<mavpin:vehicle gravity="9.81"/>', '<!-- <!ENTITY x "y"> -->', '<![CDATA[ <!DOCTYPE x> ]]>',
    '<?pi <!ENTITY?>', '<link name="extra"/>', '<joint name="j" type="fixed"><parent link="base_link"/>'
    '<child link="extra"/></joint>', '<mavpin:motor rotor="nope" resistance="1" torque_constant="1"/>',
    '<gazebo><plugin name="p"><rotor>1</rotor></plugin></gazebo>', '<rotor name="r"/>', '&amp;', '&foo;',
    '<link name="l2"><inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" '
    'iyz="0" izz="1e-4"/></inertial></link><joint name="j2" type="revolute"><parent link="base_link"/>'
    '<child link="l2"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>',
]


@st.composite
def structure_mutation(draw, text: str) -> str:
    lines = text.split("\n")
    body = list(range(2, len(lines) - 2))  # element lines between <robot> and </robot>
    if len(body) < 2:
        return text[:draw(st.integers(0, len(text)))]
    how = draw(st.integers(0, 5))
    i, j = draw(st.sampled_from(body)), draw(st.sampled_from(body))
    if how == 0:
        del lines[i]
    elif how == 1:
        lines.insert(j, lines[i])
    elif how == 2:
        lines[i], lines[j] = lines[j], lines[i]
    elif how == 3:
        lines.insert(i, draw(st.sampled_from(_SNIPPETS)))
    elif how == 4:  # nest one element inside another one's first child position
        moved = lines.pop(i).strip()
        target = lines[min(j, len(lines) - 3)]
        k = target.find(">")
        lines[min(j, len(lines) - 3)] = target[:k + 1] + moved + target[k + 1:] if k > 0 else target
    else:
        return text[:draw(st.integers(0, len(text)))]
    return "\n".join(lines)


@st.composite
def encoded(draw, text: str) -> bytes:
    text = text.replace('name="test_quad"', 'name="test_quad_\u00e9"') if draw(st.booleans()) else text
    how = draw(st.sampled_from(["utf-8", "bom", "utf-16", "utf-16-le-decl", "latin-1-decl", "latin-1",
                                "wrong-decl", "utf-16-no-decl"]))
    decl = '<?xml version="1.0"?>'
    if how == "utf-8":
        return text.encode()
    if how == "bom":
        return b"\xef\xbb\xbf" + text.encode()
    if how == "utf-16":
        return text.replace(decl, '<?xml version="1.0" encoding="UTF-16"?>').encode("utf-16")
    if how == "utf-16-le-decl":
        return text.replace(decl, '<?xml version="1.0" encoding="UTF-16"?>').encode("utf-16-le")
    if how == "utf-16-no-decl":
        return text.replace(decl, "").encode("utf-16-le")
    if how == "latin-1-decl":
        return text.replace(decl, '<?xml version="1.0" encoding="ISO-8859-1"?>').encode("latin-1", "replace")
    if how == "latin-1":
        return text.encode("latin-1", "replace")
    return text.replace(decl, '<?xml version="1.0" encoding="UTF-16"?>').encode()


def _floats_of(el, attr, default):
    text = None if el is None else el.get(attr)
    return np.array(default if text is None else [float(t) for t in text.split()], dtype=float)


def _rpy(r, p, y):
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return (np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]]) @ np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
            @ np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]]))


def _pose(el) -> np.ndarray:
    o = None if el is None else el.find("origin")
    T = np.eye(4)
    T[:3, :3] = _rpy(*_floats_of(o, "rpy", (0, 0, 0)))
    T[:3, 3] = _floats_of(o, "xyz", (0, 0, 0))
    return T


def check_as_stated(data: bytes, v) -> None:
    """The loaded vehicle is exactly what the file says (independent reading of ``data``)."""
    root = ET.fromstring(data)
    links = {el.get("name"): el for el in root.findall("link")}
    joints = {el.get("name"): el for el in root.findall("joint")}
    parent_of = {j.find("child").get("link"): j for j in joints.values()}
    (base,) = [name for name in links if name not in parent_of]
    T, group = {base: np.eye(4)}, {base: "root_joint"}
    order = [base]
    for link in order:  # breadth first from the root
        for jname, j in joints.items():
            if j.find("parent").get("link") == link:
                child = j.find("child").get("link")
                T[child] = T[link] @ _pose(j)
                group[child] = group[link] if j.get("type") == "fixed" else jname
                order.append(child)
    model = v.model
    moving = {n for n, j in joints.items() if j.get("type") != "fixed"}
    assert set(model.names[2:]) == moving and len(model.names) == len(moving) + 2
    d = model.createData()
    pin.forwardKinematics(model, d, pin.neutral(model))
    total_file, group_mass = pin.Inertia.Zero(), dict.fromkeys(["root_joint", *moving], 0.0)
    for name, el in links.items():
        inertial = el.find("inertial")
        if inertial is None:
            continue
        m = float(inertial.find("mass").get("value"))
        I_el = inertial.find("inertia")
        c = {k: float(I_el.get(k)) if I_el is not None else 0.0 for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
        I = np.array([[c["ixx"], c["ixy"], c["ixz"]], [c["ixy"], c["iyy"], c["iyz"]], [c["ixz"], c["iyz"], c["izz"]]])
        Tc = T[name] @ _pose(inertial)
        total_file += pin.Inertia(m, Tc[:3, 3], Tc[:3, :3] @ I @ Tc[:3, :3].T)
        group_mass[group[name]] += m
    for jname, mass in group_mass.items():
        assert model.inertias[model.getJointId(jname)].mass == pytest.approx(mass, rel=1e-12, abs=1e-300)
    total_pin = pin.Inertia.Zero()
    for jid in range(1, model.njoints):
        total_pin += d.oMi[jid].act(model.inertias[jid])
    A, B = total_file.matrix(), total_pin.matrix()
    assert np.max(np.abs(A - B)) <= 1e-9 * max(np.max(np.abs(A)), 1e-300)
    for jname in moving:  # joint frames and axes
        jid = model.getJointId(jname)
        child = joints[jname].find("child").get("link")
        np.testing.assert_allclose(d.oMi[jid].homogeneous, T[child], atol=1e-9 * (1 + np.abs(T[child]).max()))
        a = _floats_of(joints[jname].find("axis"), "xyz", (1, 0, 0))
        np.testing.assert_allclose(np.asarray(d.joints[jid].S).ravel()[3:], a / np.linalg.norm(a), atol=1e-12)
    rotors = {el.get("name"): el for el in root.iter(f"{{{NS}}}rotor")}
    assert {r.name for r in v.rotors} == set(rotors) and len(v.rotors) == len(rotors)
    for r in v.rotors:
        el = rotors[r.name]
        assert (r.joint_name, r.link_name if r.joint_name is None else el.get("link")) == (el.get("joint"), el.get("link"))
        assert (r.spin, r.speed_max, r.speed_min) == (int(float(el.get("spin"))), float(el.get("speed_max")),
                                                    float(el.get("speed_min", "0")))
        np.testing.assert_array_equal(r.k_thrust, np.broadcast_to(_floats_of(el, "k_thrust", ()), (3,)))
        if r.joint_name is not None:
            a = _floats_of(joints[r.joint_name].find("axis"), "xyz", (1, 0, 0))
            np.testing.assert_allclose(r.axis, float(el.get("direction", "1")) * a / np.linalg.norm(a), atol=1e-15)
    assert len(v.body_drag) == len(list(root.iter(f"{{{NS}}}body_drag")))


def load_or_refuse(path, data: bytes) -> str:
    """Load ``data`` written to ``path``; ``"loaded"`` or ``"refused"`` (anything else fails)."""
    path.write_bytes(data)
    start = time.perf_counter()
    try:
        v = mavpin.load_vehicle(path)
    except VehicleFormatError as err:
        assert time.perf_counter() - start < LOAD_SECONDS
        msg = str(err)
        assert msg.startswith(path.name), msg  # names the file ...
        assert err.element is not None or err.line is not None, msg  # ... and where in it
        assert err.element is None or printable(err.element) in msg, msg
        assert printable(msg) == msg  # no raw control characters
        if currently_in_test_context():
            event("refused")
        return "refused"
    assert time.perf_counter() - start < LOAD_SECONDS
    check_as_stated(data, v)
    if currently_in_test_context():
        event("loaded")
    return "loaded"


@pytest.fixture(scope="module")
def fuzz_file(tmp_path_factory):
    return tmp_path_factory.mktemp("fuzz") / "fuzz.urdf"


def test_fuzz_oracle_accepts_the_unmutated_file(fuzz_file):
    """The oracle itself: the unmutated file loads as stated; a wrong mass would be caught."""
    assert load_or_refuse(fuzz_file, BASE.encode()) == "loaded"
    v = mavpin.load_vehicle(fuzz_file)
    with pytest.raises(AssertionError):
        check_as_stated(BASE.replace('<mass value="1.0"/>', '<mass value="1.5"/>').encode(), v)
    with pytest.raises(AssertionError):
        check_as_stated(BASE.replace('speed_max="1000"', 'speed_max="999"', 1).encode(), v)


@settings(FUZZ, max_examples=1000)
@given(st.data())
def test_fuzz_attribute_values(fuzz_file, data):
    load_or_refuse(fuzz_file, data.draw(attribute_mutation(BASE)).encode())


@settings(FUZZ, max_examples=300)
@given(st.data())
def test_fuzz_element_names(fuzz_file, data):
    load_or_refuse(fuzz_file, data.draw(element_mutation(BASE)).encode())


@settings(FUZZ, max_examples=150)
@given(st.data())
def test_fuzz_namespaces(fuzz_file, data):
    text = data.draw(namespace_mutation(BASE))
    if data.draw(st.booleans()):
        text = data.draw(element_mutation(text))
    load_or_refuse(fuzz_file, text.encode())


@settings(FUZZ, max_examples=500)
@given(st.data())
def test_fuzz_structure(fuzz_file, data):
    load_or_refuse(fuzz_file, data.draw(structure_mutation(BASE)).encode())


@settings(FUZZ, max_examples=200)
@given(st.data())
def test_fuzz_encodings(fuzz_file, data):
    text = data.draw(attribute_mutation(BASE)) if data.draw(st.booleans()) else BASE
    load_or_refuse(fuzz_file, data.draw(encoded(text)))


@settings(FUZZ, max_examples=400)
@given(st.data())
def test_fuzz_combined(fuzz_file, data):
    text = BASE
    for _ in range(data.draw(st.integers(2, 4))):
        mutation = data.draw(st.sampled_from([attribute_mutation, element_mutation, namespace_mutation,
                                              structure_mutation]))
        text = data.draw(mutation(text))
    load_or_refuse(fuzz_file, data.draw(encoded(text)))


BUNDLED = [p.read_text(encoding="utf-8") for p in
           sorted((Path(__file__).resolve().parents[1] / "urdf").glob("*.urdf"))]


def test_fuzz_oracle_accepts_every_bundled_urdf(fuzz_file):
    assert len(BUNDLED) >= 8
    for text in BUNDLED:
        assert load_or_refuse(fuzz_file, text.encode()) == "loaded"


@settings(FUZZ, max_examples=500)
@given(st.data())
def test_fuzz_bundled_vehicles(fuzz_file, data):
    """The bundled URDFs (tilt rotors, wings, arms, massless rotors), one or two mutations each."""
    text = data.draw(st.sampled_from(BUNDLED))
    for _ in range(data.draw(st.integers(1, 2))):
        mutation = data.draw(st.sampled_from([attribute_mutation, element_mutation, structure_mutation,
                                              namespace_mutation]))
        text = data.draw(mutation(text))
    load_or_refuse(fuzz_file, data.draw(encoded(text)))


SIDECAR = ('urdf = "plain.urdf"\n[vehicle]\ngravity = 9.8\n' + SIDECAR_ROTORS
           + '[[motor]]\nrotor = "rotor0"\nresistance = 0.2\ntorque_constant = 0.01\n'
           + '[[body_drag]]\nlink = "base_link"\nlinear = [0.1, 0.1, 0.2]\n')
_TOML_VALUES = ["1000", "1_000", "1e400", "inf", "nan", "-1", "0", "0x10", "0o7", '"1000"', '"rotor0"',
                '"rotor0_joint"', '""', '"\\u001b[2J"', "[1, 2, 3]", "[1, 2]", "[[1]]", "[]", "{ a = 1 }",
                "true", "1979-05-27", "3.8e-6", "1e308", "1e-300", '"base_link"', "'x'"]


@st.composite
def toml_mutation(draw, text: str) -> str:
    lines = text.split("\n")
    keyed = [i for i, line in enumerate(lines) if " = " in line]
    i = draw(st.sampled_from(keyed))
    key = lines[i].split(" = ", 1)[0]
    how = draw(st.integers(0, 4))
    if how <= 1:
        value = draw(st.sampled_from(_TOML_VALUES)) if how == 0 else _number_text(draw)
        lines[i] = f"{key} = {value}"
    elif how == 2:
        lines[i] = draw(st.sampled_from(["x" + key, key.upper(), "mavpin:" + key])) + " = " + lines[i].split(" = ", 1)[1]
    elif how == 3:
        del lines[i]
    else:
        headers = [k for k, line in enumerate(lines) if line.startswith("[")]
        k = draw(st.sampled_from(headers))
        lines[k] = draw(st.sampled_from(["[rotor]", "[[rotors]]", "[[vehicle]]", "[[wing]]", "[[motor]]", "[[rotor]",
                                         "[rotor.x]"]))
    return "\n".join(lines)


def check_sidecar_as_stated(text: str, v) -> None:
    import tomllib

    doc = tomllib.loads(text)
    rotors = {t["name"]: t for t in doc.get("rotor", [])}
    assert {r.name for r in v.rotors} == set(rotors) and len(v.rotors) == len(rotors)
    for r in v.rotors:
        t = rotors[r.name]
        assert (r.joint_name, r.spin, r.speed_max) == (t["joint"], t["spin"], float(t["speed_max"]))
        np.testing.assert_array_equal(r.k_thrust, np.broadcast_to(np.asarray(t["k_thrust"], float), (3,)))
    assert v.gravity_world[2] == -float(doc.get("vehicle", {}).get("gravity", 9.81))
    assert v.mass == pytest.approx(1.04, rel=1e-12)  # the URDF is untouched


@pytest.fixture(scope="module")
def fuzz_sidecar(tmp_path_factory):
    folder = tmp_path_factory.mktemp("fuzz_sidecar")
    (folder / "plain.urdf").write_text(plain_quad())
    return folder / "side.toml"


def test_fuzz_sidecar_oracle(fuzz_sidecar):
    fuzz_sidecar.write_text(SIDECAR)
    check_sidecar_as_stated(SIDECAR, mavpin.load_vehicle(fuzz_sidecar))


@settings(FUZZ, max_examples=300)
@given(st.data())
def test_fuzz_sidecar(fuzz_sidecar, data):
    """Sidecar TOML: values of every type, key names, deleted keys, wrong headers."""
    text = SIDECAR
    for _ in range(data.draw(st.integers(1, 2))):
        text = data.draw(toml_mutation(text))
    fuzz_sidecar.write_text(text, encoding="utf-8")
    start = time.perf_counter()
    try:
        v = mavpin.load_vehicle(fuzz_sidecar)
    except VehicleFormatError as err:
        msg = str(err)
        assert msg.startswith(fuzz_sidecar.name) and printable(msg) == msg, msg
        assert err.element is not None or err.line is not None or "(at line" in msg, msg
        event("refused")
    else:
        check_sidecar_as_stated(text, v)
        event("loaded")
    assert time.perf_counter() - start < LOAD_SECONDS
