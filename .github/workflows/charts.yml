# Rebuild and publish the load charts on every push (README "Continuous integration").
# A failing test, an invalid config or a chart that no longer matches charts/ fails the job;
# the rebuilt charts are uploaded as the build's artifact either way.
name: charts

on: [push]

jobs:
  charts:
    runs-on: ubuntu-latest
    timeout-minutes: 60
    env:
      MPLBACKEND: Agg
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: "3.11"
      - name: Install the package with the test extras
        run: pip install -e '.[test]'
      - name: Run the tests
        run: pytest
      - name: Validate every config
        run: crane-chart validate configs/*.yaml
      - name: Rebuild every chart and family, compare with the stored charts
        run: crane-chart sweep configs/*.yaml --out artifacts --check charts --quiet
      - name: Slewing-sector charts of the COLES 930
        run: crane-chart sweep configs/coles930.yaml --slew front,rear,360 --out artifacts/slewing --quiet
      - name: Upload the rebuilt charts
        if: always()
        uses: actions/upload-artifact@v4
        with:
          name: charts
          path: artifacts/
