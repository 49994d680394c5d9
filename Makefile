.PHONY: dev lint test bench reproduction

dev:
	python3 -m pip install -e '.[test]'

lint:
	cargo fmt --all --check
	cargo clippy --workspace --all-targets -- -D warnings
	python3 -m ruff check python tests bench examples
	python3 -m ruff format --check python tests bench examples
	python3 -m mypy

test:
	cargo test -p sensynth-core
	python3 -m pytest

bench:
	python3 bench/run.py --quick

reproduction:
	python3 bench/reproduction.py
