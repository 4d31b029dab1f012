from pathlib import Path

from shared import keys

README = Path(__file__).resolve().parents[2] / "README.md"


def test_the_readme_key_table_is_the_key_modules_table():
    assert keys.markdown() in README.read_text()
