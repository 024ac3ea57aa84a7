"""Strict bounded YAML reading: YAML 1.2 numbers, duplicate keys, no aliases, size and node caps."""

import pytest
import yaml

from mobmanip_planner.core.io.scenario_error import ScenarioError
from mobmanip_planner.core.io.yaml_reading import MAX_YAML_NODES, StrictLoader, load_yaml_text, read_text_file


def test_yaml_12_numbers_and_strict_mappings():
    data = load_yaml_text("a: 1e-3\nb: 010\nc: yes\nd: 1:20\ne: .inf\nf: 0x10\n", "t.yaml")
    assert data == {"a": 1e-3, "b": 10, "c": "yes", "d": "1:20", "e": float("inf"), "f": 16}
    with pytest.raises(ScenarioError, match=r"duplicate key 'goal' \(line 2"):
        load_yaml_text("goal: [1, 2, 3]\ngoal: [3, 2, 1]\n", "t.yaml")
    with pytest.raises(ScenarioError, match="anchors and aliases"):
        load_yaml_text("a: &x [1, 2]\nb: *x\n", "t.yaml")


def test_the_pure_python_loader_is_as_strict_as_the_libyaml_one():
    assert yaml.load("a: 1e-3\nb: 010\nc: on\n", Loader=StrictLoader) == {"a": 1e-3, "b": 10, "c": "on"}
    for text, error in (("a: 1\na: 2\n", "duplicate key"), ("a: &x 1\nb: *x\n", "anchors and aliases")):
        with pytest.raises(yaml.YAMLError, match=error):
            yaml.load(text, Loader=StrictLoader)


def test_more_yaml_nodes_than_the_cap_are_refused_before_anything_is_built():
    text = "a: [" + ", ".join("1" for _ in range(MAX_YAML_NODES)) + "]\n"
    with pytest.raises(ScenarioError, match=f"more than {MAX_YAML_NODES} YAML nodes"):
        load_yaml_text(text, "big.yaml")


def test_a_text_file_is_read_bounded_and_must_be_utf8_without_nul(tmp_path):
    good = tmp_path / "good.yaml"
    good.write_text("goal: [1, 2, 3]\n")
    assert read_text_file(good) == "goal: [1, 2, 3]\n"
    big = tmp_path / "big.yaml"
    big.write_bytes(b"#" * 101)
    with pytest.raises(ScenarioError, match="larger than the limit of 0.0001 MB"):
        read_text_file(big, max_bytes=100)
    nul = tmp_path / "nul.yaml"
    nul.write_bytes(b"a: 1\x00\n")
    with pytest.raises(ScenarioError, match="not a text file"):
        read_text_file(nul)
    latin = tmp_path / "latin.yaml"
    latin.write_bytes(b"a: \xe9\n")
    with pytest.raises(ScenarioError, match=r"robot file .* is not UTF-8 text \(byte 3"):
        read_text_file(latin, what="robot file")
    with pytest.raises(ScenarioError, match="cannot read scenario"):
        read_text_file(tmp_path / "missing.yaml")
