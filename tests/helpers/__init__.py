"""What several test modules build: hand-made worlds, action sequences and world files.
Fixtures stay in conftest.py files; everything a test imports by name lives here."""
