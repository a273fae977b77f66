"""Hotspot names joined into one string per message field, and read back from either layout."""
from types import SimpleNamespace

import pytest
from bogie_common.hotspot_names import hotspot_names, join_names, split_names


@pytest.mark.parametrize("names", [[], [""], ["centroid"], ["", ""], ["z1", "corner:12", "centroid"],
                                   ["weld toe 3 – Ø", "CHEXA 7 corner:5", " spaced "]])
def test_names_split_back_to_the_list_they_were_joined_from(names):
    assert split_names(join_names(names), len(names)) == names


def test_a_name_with_a_newline_is_refused_with_the_field_named():
    with pytest.raises(ValueError, match=r"hotspot labels: 'a\\nb' contains a newline"):
        join_names(["ok", "a\nb"], "hotspot labels")


def test_a_count_that_does_not_match_shows_in_the_length():
    # the caller (the fatigue monitor) refuses a block whose names and ids differ in number
    assert len(split_names("z1\nz2", 3)) == 2 and split_names("", 0) == []


def test_both_layouts_read_the_same():
    old = SimpleNamespace(element_ids=[5, 6], points=["z1", "centroid"], labels=["a", "b"])     # string[] bags
    new = SimpleNamespace(element_ids=[5, 6], points_joined="z1\ncentroid", labels_joined="a\nb")
    empty = SimpleNamespace(element_ids=[], points_joined="", labels_joined="")
    assert hotspot_names(old) == hotspot_names(new) == (["z1", "centroid"], ["a", "b"])
    assert hotspot_names(empty) == ([], [])
