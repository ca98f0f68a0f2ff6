# Set-up and entry points. `make run` runs the default campaign, `make test`
# the test suite; both create the virtual environment and build the plugin
# first, and do nothing twice. `make run CONFIG=config/smoke.yaml` runs another
# campaign's config, `CORES=N` on N cores.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
PLUGIN := build/plugin/spgplugin.so
CORES ?= 2

.PHONY: all setup plugin run test lint report clean

all: setup

$(BIN)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[dev]'
	touch $@

# Built aside, then renamed into place: a job that loads the plugin while it is being
# rebuilt gets the old one or the new one, never a half-written file.
$(PLUGIN): $(BIN)/.installed $(wildcard plugin/*.cpp plugin/*.h plugin/CMakeLists.txt plugin/cmake/*.cmake)
	PATH="$(CURDIR)/$(BIN):$$PATH" cmake -S plugin -B build/plugin-build \
	    -DPython3_EXECUTABLE="$(CURDIR)/$(BIN)/python" -DCMAKE_BUILD_TYPE=Release
	cmake --build build/plugin-build --parallel $(CORES)
	mkdir -p $(@D)
	cp build/plugin-build/spgplugin.so $@.tmp
	mv -f $@.tmp $@

plugin: $(PLUGIN)

setup: $(BIN)/.installed $(PLUGIN)

run: setup
	$(BIN)/snakemake --cores $(CORES) $(if $(CONFIG),--configfile $(CONFIG) --replace-workflow-config)

report: setup
	$(BIN)/snakemake --cores $(CORES) --report results/report.html

test: setup
	PATH="$(CURDIR)/$(BIN):$$PATH" $(BIN)/pytest

lint: setup
	$(BIN)/ruff check analysis tests workflow/scripts
	$(BIN)/snakemake --lint

clean:
	rm -rf build
