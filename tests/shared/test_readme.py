from pathlib import Path

from shared.bus import key_table_markdown

README = Path(__file__).resolve().parents[2] / "README.md"


def test_the_readme_key_table_is_the_bus_modules_table():
    assert key_table_markdown() in README.read_text()
