"""The README's Python examples run (from the repository's root, as written)."""

import re



def python_blocks(root):
    text = (root / "README.md").read_text()
    return re.findall(r"```python\n(.*?)```", text, re.S)


def test_the_readme_has_the_three_lines(root):
    blocks = python_blocks(root)
    assert blocks[0].strip().splitlines() == [
        "import illum",
        "scene = illum.Scene.phong_grid()",
        "illum.render(scene, width=480, height=270)",
    ]


def test_the_readme_examples_run(root, monkeypatch):
    monkeypatch.chdir(root)
    blocks = python_blocks(root)
    assert len(blocks) >= 2
    for block in blocks:
        exec(compile(block, "README.md", "exec"), {})


def test_the_three_lines_make_the_readme_figure(root):
    import illum

    scene = illum.Scene.phong_grid()
    image = illum.render(scene, width=480, height=270)
    assert image._repr_png_() == (root / "docs" / "images" / "python-three-lines.png").read_bytes()
