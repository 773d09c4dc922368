import pytest

from pipeline.errors import InputError
from pipeline.human.markersets import load_markerset, parse_markerset


def _doc(**extra):
    doc = {"name": "c", "markers": {f"U{i}": {"segment": "upper_arm", "cluster": "U"} for i in range(1, 4)}}
    doc["landmarks"] = {"LEP": {"cluster": "U", "mirror": "LLEP"}}
    doc["joint_centres"] = {
        "EJC": {"segment": "upper_arm", "at": {"upper_arm": [0, 0, -1]}, "from": ["LEP"], "cluster": "U"}
    }
    doc.update(extra)
    return doc


def test_clusters_landmarks_and_joint_centres_parse():
    ms = parse_markerset(_doc(), "c.yaml")
    assert ms.clusters == {"U": ("U1", "U2", "U3")}
    assert all(m.placed for m in ms.markers)  # cluster markers are placed by the calibration
    assert ms.landmarks == {"LEP": "U"} and ms.mirror_names()["LLEP"] == "LEP"
    (ejc,) = ms.joint_centres
    assert ejc.parts == ("LEP",) and ejc.cluster == "U" and ejc.frame == 11


@pytest.mark.parametrize(
    "change, words",
    [
        (lambda d: d["markers"].pop("U3"), "cluster 'U' has 2 markers"),
        (lambda d: d["joint_centres"]["EJC"].update({"from": ["MEP"]}), "'from' names MEP"),
        (lambda d: d["joint_centres"]["EJC"].update({"cluster": "F"}), "cluster 'F' is not one of"),
        (lambda d: d["landmarks"].update({"SPR": {"cluster": "F"}}), "landmarks: SPR"),
        (lambda d: d["joint_centres"]["EJC"].update({"shift": [0, 1]}), "shift must be [x, y, z]"),
    ],
)
def test_a_broken_cluster_set_is_an_error_naming_the_entry(change, words):
    doc = _doc()
    change(doc)
    with pytest.raises(InputError, match=words.replace("[", r"\[").replace("]", r"\]")):
        parse_markerset(doc, "c.yaml")


def test_ue_adl_set_covers_both_arms_through_mirroring():
    ms = load_markerset("ue_adl")
    swap = ms.mirror_names()
    assert set(ms.clusters) == {"RSHO", "LSHO", "RUAR", "RLAR", "RHAN"}
    assert {swap[f"L{n}"] for n in ("UAR1", "LAR4", "HAN2", "FTP", "LEP", "SPU", "FB", "GTH")} == {
        f"R{n}" for n in ("UAR1", "LAR4", "HAN2", "FTP", "LEP", "SPU", "FB", "GTH")
    }
    assert swap["LSHO1"] == "RSHO1" and swap["RSHO1"] == "LSHO1"
    assert ms.segments_observed == ("thorax", "upper_arm", "forearm", "hand")  # no pelvis, no head
