"""The site's build hook: the generated pages (`insertctl.docs`) and the committed figures of
results/ become files of the site, so that they are read from the code and the results each
time the site is built, never copied by hand."""

from __future__ import annotations

from pathlib import Path

from mkdocs.structure.files import File


def on_files(files, config):
    from insertctl.docs import pages

    for uri, content in pages().items():
        files.append(File.generated(config, uri, content=content))
    root = Path(config.config_file_path).parent
    for png in sorted((root / "results").glob("**/*.png")):
        uri = "results/" + png.relative_to(root / "results").as_posix()
        files.append(File.generated(config, uri, abs_src_path=str(png)))
    return files
