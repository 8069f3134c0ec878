"""Bad vehicle files: one test per class of mistake.

Each test writes a small valid vehicle (``test_description_helpers``), breaks one thing and
checks that loading raises ``VehicleFormatError`` whose message names the file, the offending
element and value, and says what would be right. Nothing is half-loaded: an error is raised
before any Vehicle exists.
"""
from __future__ import annotations

import re

import numpy as np
import pytest

import mavpin
from mavpin import VehicleFormatError
from mavpin.description.errors import VehicleFileNotFoundError
from test_description_helpers import NS, quad_urdf, tilt_urdf, write

ROTOR1 = ('<mavpin:rotor name="rotor1" joint="rotor1_joint" spin="1" direction="-1" '
          'k_thrust="3.8e-6" k_drag="2.2e-8" speed_max="1000"/>')
BASE_INERTIA = '<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.018"/>'


def load_error(tmp_path, text, name="bad.urdf") -> VehicleFormatError:
    path = write(tmp_path, text, name)
    with pytest.raises(VehicleFormatError) as info:
        mavpin.load_vehicle(path)
    err = info.value
    assert isinstance(err, ValueError)
    assert str(err).startswith(name), str(err)  # the file is named first
    assert err.file == path
    return err


def replaced(old: str, new: str, text: str | None = None) -> str:
    text = quad_urdf() if text is None else text
    assert old in text, old
    return text.replace(old, new, 1)


def test_valid_files_load(tmp_path):
    """The unbroken files load (so every failure below is caused by the one mutation)."""
    assert mavpin.load_vehicle(write(tmp_path, quad_urdf())).n_rotors == 4
    assert mavpin.load_vehicle(write(tmp_path, tilt_urdf(), "t.urdf")).n_rotors == 2


def test_malformed_xml(tmp_path):
    err = load_error(tmp_path, replaced('<link name="rotor2_link">', '<link name="rotor2_link"'))
    assert "malformed XML" in str(err) and err.line is not None and re.match(r"bad\.urdf:\d+: ", str(err))
    err = load_error(tmp_path, replaced(f' xmlns:mavpin="{NS}"', ""), "nons.urdf")
    assert "malformed XML" in str(err) and f'xmlns:mavpin="{NS}"' in str(err)
    err = load_error(tmp_path, "<robot><link name='a'/>", "truncated.urdf")
    assert "malformed XML" in str(err)
    err = load_error(tmp_path, '<sdf version="1.6"><model name="m"/></sdf>', "sdf.urdf")
    assert "<sdf>" in str(err) and "root element must be <robot>" in str(err)


def test_error_is_picklable_with_its_attributes(tmp_path):
    import pickle

    err = load_error(tmp_path, replaced('spin="1" direction="-1"', 'spin="2" direction="-1"'))
    copy = pickle.loads(pickle.dumps(err))
    assert (str(copy), copy.file, copy.line, copy.element, copy.value) == (
        str(err), err.file, err.line, '<mavpin:rotor name="rotor1">', "2")


def test_missing_file(tmp_path):
    missing = tmp_path / "nowhere.urdf"
    with pytest.raises(VehicleFormatError, match=r'vehicle file ".*nowhere\.urdf" does not exist') as info:
        mavpin.load_vehicle(missing)
    assert isinstance(info.value, FileNotFoundError) and isinstance(info.value, VehicleFileNotFoundError)
    with pytest.raises(VehicleFileNotFoundError, match=r'"no_such_vehicle" is neither a bundled vehicle'):
        mavpin.load_vehicle("no_such_vehicle")
    (tmp_path / "side.toml").write_text('urdf = "gone.urdf"\n')
    with pytest.raises(VehicleFileNotFoundError, match=r'side\.toml: key urdf: file ".*gone\.urdf" does not exist'):
        mavpin.load_vehicle(tmp_path / "side.toml")
    text = replaced('<mavpin:analytic CL0="0.1" CD0="0.03" oswald="0.8"/>',
                    '<mavpin:table file="missing.csv"/>', tilt_urdf())
    err = load_error(tmp_path, text)
    assert '<mavpin:table file="missing.csv">' in str(err) and "does not exist" in str(err)


@pytest.mark.parametrize("old, new, element, value", [
    ('joint="rotor1_joint"', 'joint="rotor9_joint"', '<mavpin:rotor name="rotor1">', 'joint="rotor9_joint"'),
    ('<mavpin:motor rotor="rotor2"', '<mavpin:motor rotor="rotorX"', '<mavpin:motor rotor="rotorX">', 'rotor="rotorX"'),
    ('<mavpin:body_drag link="base_link"', '<mavpin:body_drag link="body"', '<mavpin:body_drag link="body">', 'link="body"'),
    ("", '<mavpin:motor joint="tilt9" resistance="1" torque_constant="0.1"/>', '<mavpin:motor joint="tilt9">', 'joint="tilt9"'),
    ("", '<mavpin:wing name="w" link="wing_link" area="0.1" chord="0.1"><mavpin:analytic/></mavpin:wing>',
     '<mavpin:wing name="w">', 'link="wing_link"'),
    ("", '<mavpin:rotor name="extra" link="frame_x" spin="1" k_thrust="1e-6" k_drag="1e-8" speed_max="9"/>',
     '<mavpin:rotor name="extra">', 'link="frame_x"'),
    ('<child link="rotor3_link"/>', '<child link="rotor3_lnk"/>', '<joint name="rotor3_joint">', 'rotor3_lnk'),
])
def test_unknown_joint_link_or_frame_reference(tmp_path, old, new, element, value):
    text = replaced(old, new) if old else quad_urdf(extra=new)
    msg = str(load_error(tmp_path, text))
    assert element in msg and value in msg and "unknown" in msg


@pytest.mark.parametrize("jtype", ["fixed", "prismatic"])
def test_rotor_joint_of_the_wrong_type(tmp_path, jtype):
    limit = '<limit lower="0" upper="1" effort="1" velocity="1"/>' if jtype == "prismatic" else ""
    text = replaced('<joint name="rotor1_joint" type="continuous">', f'<joint name="rotor1_joint" type="{jtype}">{limit}')
    msg = str(load_error(tmp_path, text))
    assert '<mavpin:rotor name="rotor1">' in msg and f'type="{jtype}"' in msg
    assert "must be continuous or revolute" in msg


@pytest.mark.parametrize("old, new, element, value", [
    ('<origin xyz="0 0.2 0.02" rpy="0 0 0"/><axis xyz="0 0 1"/>', '<origin xyz="0 0.2 0.02" rpy="0 0 0"/><axis xyz="0 0 0"/>',
     '<joint name="rotor1_joint"> <axis>', 'axis xyz="0 0 0"'),
    ('<origin xyz="0 0.2 0.02" rpy="0 0 0"/><axis xyz="0 0 1"/>', '<origin xyz="0 0.2 0.02" rpy="0 0 0"/><axis xyz="0 nan 1"/>',
     '<joint name="rotor1_joint"> <axis>', 'xyz="0 nan 1"'),
    (None, 'axis="0 0 0"', '<mavpin:rotor name="fixed">', 'axis="0 0 0"'),
    (None, 'axis="0 0 inf"', '<mavpin:rotor name="fixed">', 'axis="0 0 inf"'),
])
def test_zero_or_non_finite_axis(tmp_path, old, new, element, value):
    text = replaced(old, new) if old else replaced('axis="0 0 3"', new, tilt_urdf())
    msg = str(load_error(tmp_path, text))
    assert element in msg and value in msg
    assert ("non-zero" in msg) or ("finite" in msg)


@pytest.mark.parametrize("mass", ["0", "-1.0"])
def test_non_positive_mass(tmp_path, mass):
    msg = str(load_error(tmp_path, replaced('<mass value="1.0"/>', f'<mass value="{mass}"/>')))
    assert '<link name="base_link"> <mass>' in msg and f'mass value="{float(mass):g}"' in msg
    assert "must be positive (kg)" in msg


def test_massless_pure_frame_link_is_allowed(tmp_path):
    """Mass 0 with zero inertia is a pure frame (docs/vehicle-format.md), not an error."""
    text = quad_urdf(extra='<link name="imu"><inertial><mass value="0"/><inertia ixx="0" ixy="0" ixz="0" '
                           'iyy="0" iyz="0" izz="0"/></inertial></link><joint name="imu_joint" type="fixed">'
                           '<parent link="base_link"/><child link="imu"/></joint>')
    assert mavpin.load_vehicle(write(tmp_path, text)).mass == pytest.approx(1.04)


@pytest.mark.parametrize("inertia", [
    '<inertia ixx="0.01" ixy="0" ixz="0" iyy="-0.01" iyz="0" izz="0.018"/>',
    '<inertia ixx="0.01" ixy="0.02" ixz="0" iyy="0.01" iyz="0" izz="0.018"/>',  # indefinite
    '<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0"/>',  # singular
    '<inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>',  # a point mass of 1 kg
])
def test_inertia_not_positive_definite(tmp_path, inertia):
    msg = str(load_error(tmp_path, replaced(BASE_INERTIA, inertia)))
    assert '<link name="base_link"> <inertia>' in msg and "not positive definite" in msg
    assert "principal moments" in msg and "all must be > 0" in msg
    assert ("a point mass is not accepted" in msg) == ('ixx="0" ixy="0" ixz="0" iyy="0"' in inertia)


def test_inertia_violating_triangle_inequality(tmp_path):
    bad = '<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.03"/>'
    msg = str(load_error(tmp_path, replaced(BASE_INERTIA, bad)))
    assert '<link name="base_link"> <inertia>' in msg and "triangle inequality" in msg
    assert "I1 + I2 = 0.02 < I3 = 0.03" in msg


@pytest.mark.parametrize("old, new, element, value", [
    ('<mass value="1.0"/>', '<mass value="nan"/>', '<link name="base_link"> <mass>', 'value="nan"'),
    ('iyy="0.01"', 'iyy="inf"', '<link name="base_link"> <inertia>', 'iyy="inf"'),
    ('<origin xyz="0.2 0 0.02"', '<origin xyz="0.2 0 NaN"', '<joint name="rotor0_joint">', 'xyz="0.2 0 NaN"'),
    ('k_thrust="3.8e-6" k_drag="2.2e-8" speed_max="1000"/>', 'k_thrust="inf" k_drag="2.2e-8" speed_max="1000"/>',
     '<mavpin:rotor name="rotor0">', 'k_thrust="inf"'),
    ('speed_max="1000"', 'speed_max="nan"', '<mavpin:rotor name="rotor0">', 'speed_max="nan"'),
    ('air_density="1.2"', 'air_density="-inf"', "<mavpin:vehicle>", 'air_density="-inf"'),
])
def test_nan_and_inf_values(tmp_path, old, new, element, value):
    msg = str(load_error(tmp_path, replaced(old, new)))
    assert element in msg and value in msg and ("finite" in msg or "positive" in msg)


@pytest.mark.parametrize("old, new, element, value, unit", [
    ('name="rotor3" joint="rotor3_joint" spin="1" direction="-1" k_thrust="3.8e-6"',
     'name="rotor3" joint="rotor3_joint" spin="1" direction="-1" k_thrust="-1e-6"',
     '<mavpin:rotor name="rotor3">', 'k_thrust="-1e-6"', "N·s²/rad²"),
    ('k_drag="2.2e-8" speed_max="1000"/>\n  <mavpin:motor rotor="rotor0"',
     'k_drag="0 0 -2.2e-8" speed_max="1000"/>\n  <mavpin:motor rotor="rotor0"',
     '<mavpin:rotor name="rotor0">', 'k_drag="0 0 -2.2e-8"', "N·m·s²/rad²"),
    ('quadratic="0.01"', 'quadratic="0.01 -0.01 0.01"', '<mavpin:body_drag link="base_link">',
     'quadratic="0.01 -0.01 0.01"', "N·s²/m²"),
    ('<mavpin:motor rotor="rotor2" resistance="0.2"', '<mavpin:motor rotor="rotor2" resistance="-0.2"',
     '<mavpin:motor rotor="rotor2">', 'resistance="-0.2"', "Ω"),
    ('speed_max="1000"/>\n  <mavpin:motor rotor="rotor1"', 'speed_min="-5" speed_max="1000"/>\n  <mavpin:motor rotor="rotor1"',
     '<mavpin:rotor name="rotor1">', 'speed_min="-5"', "rad/s"),
])
def test_negative_coefficients(tmp_path, old, new, element, value, unit):
    msg = str(load_error(tmp_path, replaced(old, new)))
    assert element in msg and value in msg and f"({unit})" in msg
    assert "non-negative" in msg or "positive" in msg


def test_exact_message_for_a_negative_thrust_coefficient(tmp_path):
    text = replaced('name="rotor3" joint="rotor3_joint" spin="1" direction="-1" k_thrust="3.8e-6"',
                    'name="rotor3" joint="rotor3_joint" spin="1" direction="-1" k_thrust="-1e-6"')
    err = load_error(tmp_path, text, "phantom2.urdf")
    assert re.fullmatch(r'phantom2\.urdf:\d+: <mavpin:rotor name="rotor3">: attribute k_thrust="-1e-6" '
                        r"must be one number or 3 numbers, finite non-negative \(N·s²/rad²\)", str(err)), str(err)
    assert err.element == '<mavpin:rotor name="rotor3">' and err.value == "-1e-6"


def test_speed_bounds_out_of_order(tmp_path):
    msg = str(load_error(tmp_path, replaced('speed_max="1000"', 'speed_min="500" speed_max="400"')))
    assert '<mavpin:rotor name="rotor0">' in msg and 'speed_max="400"' in msg and "greater than speed_min = 500" in msg


@pytest.mark.parametrize("duplicate, what", [
    (ROTOR1, 'rotor name "rotor1" is declared twice'),
    (ROTOR1.replace('name="rotor1"', 'name="rotor1b"'), 'joint "rotor1_joint" already carries rotor "rotor1"'),
])
def test_same_rotor_declared_twice(tmp_path, duplicate, what):
    msg = str(load_error(tmp_path, quad_urdf(extra=duplicate)))
    assert what in msg and "<mavpin:rotor name=" in msg


def test_more_than_one_root(tmp_path):
    text = quad_urdf(extra='<link name="stray"><inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" '
                           'ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>')
    err = load_error(tmp_path, text)
    assert "<robot>" in str(err) and "2 root links (base_link, stray)" in str(err) and "exactly one root" in str(err)


BILLION_LAUGHS = """<?xml version="1.0"?>
<!DOCTYPE robot [
  <!ENTITY lol "lol">
  <!ENTITY lol1 "&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;">
  <!ENTITY lol2 "&lol1;&lol1;&lol1;&lol1;&lol1;&lol1;&lol1;&lol1;&lol1;&lol1;">
  <!ENTITY lol3 "&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;">
  <!ENTITY lol4 "&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;">
  <!ENTITY lol5 "&lol4;&lol4;&lol4;&lol4;&lol4;&lol4;&lol4;&lol4;&lol4;&lol4;">
  <!ENTITY lol6 "&lol5;&lol5;&lol5;&lol5;&lol5;&lol5;&lol5;&lol5;&lol5;&lol5;">
  <!ENTITY lol7 "&lol6;&lol6;&lol6;&lol6;&lol6;&lol6;&lol6;&lol6;&lol6;&lol6;">
  <!ENTITY lol8 "&lol7;&lol7;&lol7;&lol7;&lol7;&lol7;&lol7;&lol7;&lol7;&lol7;">
  <!ENTITY lol9 "&lol8;&lol8;&lol8;&lol8;&lol8;&lol8;&lol8;&lol8;&lol8;&lol8;">
]>
<robot name="&lol9;"><link name="base_link"/></robot>
"""


def test_entity_expansion_billion_laughs(tmp_path):
    err = load_error(tmp_path, BILLION_LAUGHS, "laughs.urdf")
    assert "<!ENTITY>" in str(err) and "not allowed" in str(err) and err.line == 3


def test_external_entity(tmp_path):
    secret = tmp_path / "secret.txt"
    secret.write_text("TOP-SECRET")
    text = (f'<?xml version="1.0"?>\n<!DOCTYPE robot [<!ENTITY xxe SYSTEM "file://{secret}">]>\n'
            '<robot name="x"><link name="&xxe;"/></robot>\n')
    err = load_error(tmp_path, text, "xxe.urdf")
    assert "<!ENTITY>" in str(err) and "not allowed" in str(err) and "TOP-SECRET" not in str(err)
    # a bare DOCTYPE (no entities) is refused as well: nothing downstream sees a DTD
    err = load_error(tmp_path, '<?xml version="1.0"?>\n<!DOCTYPE robot SYSTEM "http://x/robot.dtd">\n'
                     + quad_urdf().split("\n", 1)[1], "dtd.urdf")
    assert "<!DOCTYPE>" in str(err) and err.line == 2


def test_secure_parser_does_not_expand_entities_itself():
    """Defence in depth: even bypassing the DOCTYPE refusal, the lxml parser settings never
    resolve external entities nor expand internal ones."""
    from lxml import etree

    from mavpin.description.xml_extension import _secure_parser

    in_text = BILLION_LAUGHS.replace('<robot name="&lol9;"><link name="base_link"/></robot>', "<robot>&lol9;</robot>")
    for doc in (BILLION_LAUGHS, in_text):
        try:  # either libxml2 refuses the amplification, or the entity stays unexpanded
            root = etree.fromstring(doc.encode(), _secure_parser())
        except etree.XMLSyntaxError as e:
            assert "amplification" in str(e)
        else:
            assert len(root.get("name") or "") + len("".join(root.itertext())) < 100
    xxe = b'<!DOCTYPE r [<!ENTITY x SYSTEM "file:///etc/hostname">]><r>&x;</r>'
    assert "".join(etree.fromstring(xxe, _secure_parser()).itertext()) == "&x;"  # left unresolved


@pytest.mark.parametrize("extra, element, value", [
    ('<mavpin:rotor name="r9" link="base_link" spin="1" k_thrust="1e-6" k_drag="1e-8" speed_max="9" '
     'thrust="3"/>', '<mavpin:rotor name="r9">', "unknown attribute thrust"),
    ('<mavpin:propeller name="p"/>', '<mavpin:propeller name="p">', "unknown mavpin element"),
    ('<mavpin:vehicle air_density="1.2" density="1.2"', "<mavpin:vehicle>", "unknown attribute density"),
    ('<mavpin:rotor name="rotor0" joint="rotor0_joint"', '<mavpin:rotor name="rotor0">',
     "unknown attribute mavpin:pitch"),
    ('<link name="base_link"', "<link>", "attribute mavpin:pitch on a URDF element"),
])
def test_unknown_mavpin_elements_and_attributes(tmp_path, extra, element, value):
    if extra.endswith("/>"):
        text = quad_urdf(extra=extra)
    elif "vehicle" in extra:
        text = replaced('<mavpin:vehicle air_density="1.2"', extra)
    else:
        text = replaced(extra, extra + ' mavpin:pitch="0.1"')
    msg = str(load_error(tmp_path, text))
    assert element in msg and value in msg and ("allowed" in msg or "not part of the mavpin format" in msg)


def test_mavpin_prefix_bound_to_the_wrong_namespace(tmp_path):
    text = quad_urdf().replace(NS, "http://mavpin.readthedocs.io/urdf/1")
    msg = str(load_error(tmp_path, text))
    assert 'prefix mavpin is bound to "http://mavpin.readthedocs.io/urdf/1"' in msg and NS in msg


def test_invalid_signs_and_missing_required_attributes(tmp_path):
    msg = str(load_error(tmp_path, replaced('spin="1" direction="-1"', 'spin="2" direction="-1"')))
    assert '<mavpin:rotor name="rotor1">' in msg and 'attribute spin="2" must be 1 or -1' in msg
    msg = str(load_error(tmp_path, replaced(' speed_max="1000"', "")))
    assert '<mavpin:rotor name="rotor0">' in msg and "missing required attribute speed_max" in msg


def test_unsupported_floating_joint(tmp_path):
    text = replaced('<joint name="rotor2_joint" type="continuous">', '<joint name="rotor2_joint" type="floating">')
    msg = str(load_error(tmp_path, text))
    assert '<joint name="rotor2_joint">' in msg and 'type="floating" is not supported' in msg


def test_sidecar_errors(tmp_path):
    (tmp_path / "v.urdf").write_text(quad_urdf())
    (tmp_path / "dup.toml").write_text('urdf = "v.urdf"\n[[rotor]]\nname = "a"\n')
    with pytest.raises(VehicleFormatError, match=r'v\.urdf:\d+: <mavpin:rotor name="rotor0">: this URDF already has mavpin '
                                                 r"elements; a sidecar \(dup\.toml\) is not merged"):
        mavpin.load_vehicle(tmp_path / "dup.toml")
    (tmp_path / "bad.toml").write_text('urdf = "v.urdf"\n[[rotor]\nname = 1\n')
    with pytest.raises(VehicleFormatError, match=r"bad\.toml: malformed TOML"):
        mavpin.load_vehicle(tmp_path / "bad.toml")
    iris = "erd:iris_description/robots/iris.urdf"
    (tmp_path / "neg.toml").write_text(f'urdf = "{iris}"\n[[rotor]]\nname = "r0"\njoint = "iris__rotor_0_joint"\n'
                                       "spin = 1\nk_thrust = -5.8e-6\nk_drag = 3.5e-7\nspeed_max = 1100.0\n")
    with pytest.raises(VehicleFormatError, match=r'neg\.toml:2: \[\[rotor\]\] #1 name="r0": key k_thrust = -5\.8e-06 must be '
                                                 r"one number or 3 numbers, finite non-negative \(N·s²/rad²\)"):
        mavpin.load_vehicle(tmp_path / "neg.toml")
    (tmp_path / "typo.toml").write_text(f'urdf = "{iris}"\n[[rotors]]\nname = "r0"\n')
    with pytest.raises(VehicleFormatError, match=r"typo\.toml: key rotors: unknown top-level key rotors"):
        mavpin.load_vehicle(tmp_path / "typo.toml")


def test_wing_and_table_errors(tmp_path):
    msg = str(load_error(tmp_path, replaced(' oswald="0.8"', ' oswald="1.5"', tilt_urdf())))
    assert "<mavpin:analytic>" in msg and 'oswald="1.5" must be in (0, 1]' in msg
    msg = str(load_error(tmp_path, replaced(' oswald="0.8"', ' oswald="0.8" alpha_stall="2"', tilt_urdf())))
    assert "<mavpin:analytic>" in msg and 'alpha_stall="2" must be in (0, π/2) (rad)' in msg
    msg = str(load_error(tmp_path, replaced('<mavpin:analytic CL0="0.1" CD0="0.03" oswald="0.8"/>', "", tilt_urdf())))
    assert '<mavpin:wing name="left">' in msg and "exactly one coefficient model" in msg
    (tmp_path / "t.csv").write_text("alpha,CL,CD,CY,Cl,Cm,Cn\n0.1,1,0,0,0,0,0\n0.0,1,0,0,0,0,0\n")
    text = replaced('<mavpin:analytic CL0="0.1" CD0="0.03" oswald="0.8"/>', '<mavpin:table file="t.csv"/>', tilt_urdf())
    with pytest.raises(VehicleFormatError, match=r"t\.csv: column alpha: alpha values must be strictly increasing"):
        mavpin.load_vehicle(write(tmp_path, text))


def test_mimic_joint_is_refused(tmp_path):
    text = replaced('<joint name="arm2_joint" type="prismatic">',
                    '<joint name="arm2_joint" type="prismatic"><mimic joint="tilt_joint" multiplier="0.1"/>', tilt_urdf())
    msg = str(load_error(tmp_path, text))
    assert '<joint name="arm2_joint">' in msg and "<mimic> joints are not supported" in msg


def test_joint_moving_no_inertia_gives_a_singular_mass_matrix(tmp_path):
    text = replaced('<link name="rotor1_link"><inertial>', '<link name="rotor1_link"><!--')
    text = text.replace('</inertial></link>\n  <link name="rotor2_link">', '--></link>\n  <link name="rotor2_link">', 1)
    msg = str(load_error(tmp_path, text))
    assert '<joint name="rotor1_joint">' in msg and "moves no mass or inertia" in msg and 'link "rotor1_link"' in msg
    # locked, the massless rotor is harmless
    assert mavpin.load_vehicle(write(tmp_path, text, "ok.urdf"), rotors="lumped").mass == pytest.approx(1.03)


def test_urdfdom_requirements_are_reported_precisely(tmp_path):
    """What Pinocchio's URDF parser would refuse with a bare "not a valid URDF model" is caught first."""
    msg = str(load_error(tmp_path, replaced(' effort="2"', "", tilt_urdf())))
    assert '<joint name="tilt_joint"> <limit>' in msg and 'needs effort="..." and velocity="..."' in msg
    msg = str(load_error(tmp_path, replaced('<robot name="test_quad"', "<robot")))
    assert "<robot>" in msg and 'needs a non-empty name="..."' in msg
    msg = str(load_error(tmp_path, replaced('upper="1.5"', 'upper=" 1.5 "', tilt_urdf())))
    assert '<joint name="tilt_joint"> <limit>' in msg and 'upper=" 1.5 " must be a finite number' in msg


def test_random_mutations_never_escape_as_other_errors(tmp_path):
    """Seeded fuzzing: every mutated file either loads or raises VehicleFormatError (no raw
    KeyError/OverflowError/urdfdom failure), and never through Pinocchio's bare parser error."""
    junk = ["", "nan", "-1", "0", "abc", "1 2", "1e400", "1e300", "1e-300", "rotorX", "continuous", "fixed", " 1 "]
    rng = np.random.default_rng(2024)
    outcomes = {"loaded": 0, "refused": 0}
    for base in (quad_urdf(), tilt_urdf()):
        attrs = list(re.finditer(r'(\w+(?::\w+)?)="([^"]*)"', base))
        for _ in range(150):
            m = attrs[rng.integers(len(attrs))]
            if rng.random() < 0.3:
                text = base[:m.start()] + base[m.end():]
            else:
                text = base[:m.start(2)] + junk[rng.integers(len(junk))] + base[m.end(2):]
            path = write(tmp_path, text, "fuzz.urdf")
            try:
                mavpin.load_vehicle(path, rotors=("bodies", "lumped", "ignored")[rng.integers(3)])
                outcomes["loaded"] += 1
            except VehicleFormatError as e:
                assert "Pinocchio cannot parse" not in str(e), (m.group(0), str(e))
                outcomes["refused"] += 1
    assert outcomes["refused"] > 200 and outcomes["loaded"] > 10


def test_bad_load_options_are_named(tmp_path):
    """A missing sidecar file and a non-boolean ``drag`` are refused, not silently ignored."""
    missing = tmp_path / "nowhere.toml"
    with pytest.raises(VehicleFileNotFoundError, match=r'sidecar file ".*nowhere\.toml" does not exist'):
        mavpin.load_vehicle(write(tmp_path, quad_urdf()), sidecar=missing)
    with pytest.raises(ValueError, match=r"drag='no' must be True or False"):
        mavpin.load_vehicle(write(tmp_path, quad_urdf()), drag="no")
    assert mavpin.load_vehicle(write(tmp_path, quad_urdf()), drag=np.bool_(False)).drag is False
