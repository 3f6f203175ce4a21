"""shearstudy.results: the command a result records and the two files it is written as."""

import json

from shearstudy import __version__, results


def test_a_result_is_written_as_json_and_markdown_with_its_command(tmp_path):
    res = {"x": 1.5, "made_by": results.made_by("analysis/demo.py", ["--out", "here"])}
    assert res["made_by"] == {"command": "python analysis/demo.py --out here", "version": __version__}
    text = results.write(tmp_path / "sub" / "demo", res, "# demo")
    assert text == "# demo"
    assert json.loads((tmp_path / "sub" / "demo.json").read_text()) == res
    assert (tmp_path / "sub" / "demo.md").read_text() == "# demo\n"
