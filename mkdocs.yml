# The documentation site: `pip install -e ".[docs]" && mkdocs build --strict` (offline; into
# build/site). The API pages are generated from the docstrings (mkdocstrings, static: nothing is
# imported); the scene-key and coefficient tables from the schema in the code (docs/_hooks).
site_name: Wrinkling sandbox
site_description: Generalized Swift-Hohenberg wrinkling on curved surfaces, built on py-pde
docs_dir: docs
site_dir: build/site
strict: true
theme:
  name: readthedocs
  navigation_depth: 3
exclude_docs: |
  _hooks/
  _data/
hooks:
  - docs/_hooks/sandbox_docs.py
validation:
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn
markdown_extensions:
  - toc:
      permalink: true
  - tables
  - admonition
  - attr_list
  - fenced_code
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            extensions:
              - docs/_hooks/griffe_pde_docstrings.py:PdeDocstrings
            docstring_options:
              # parameters are described in prose beside their annotations (a sentence may name
              # two, "r, z: ..."); the types come from the signature
              warn_unknown_params: false
              warn_missing_types: false
            docstring_style: google
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            heading_level: 2
            members_order: source
            filters: ["!^_"]
            show_if_no_docstring: false
            merge_init_into_class: true
            show_signature_annotations: true
            separate_signature: true
nav:
  - Home: index.md
  - Getting started: guide/getting_started.md
  - User guide:
      - Scenes: guide/scenes.md
      - Result files: guide/results.md
      - Resolution: guide/resolution.md
      - Protocols: guide/protocols.md
      - Sweeps: guide/sweeps.md
      - Studies: guide/studies.md
      - Steady states and continuation: guide/steady.md
      - Geometries: guide/geometries.md
      - Models and theory: guide/models.md
      - Solvers and performance: guide/solvers.md
      - Defects and noise: guide/defects_noise.md
      - Results on the seed's scenes: guide/seed_results.md
      - Operator accuracy: guide/operator_accuracy.md
      - Tests: guide/tests.md
      - The seed's conventions: seed_conventions.md
      - The pattern classifier: classifier.md
  - Notebooks:
      - A first run from Python: notebooks/first_run.md
      - A sweep with xarray: notebooks/sweep_xarray.md
      - A geometry plugin: notebooks/geometry_plugin.md
      - Fig. S1's numbers: notebooks/fig_s1.md
  - Study pages:
      - studies/wavelength_sphere_sweep.wavelength.md
      - studies/wavelength_check_sweep.wavelength.md
      - studies/hysteresis_sphere_sweep.hysteresis.md
      - studies/hysteresis_check_sweep.hysteresis.md
      - studies/hysteresis_stage_check_sweep.hysteresis.md
      - studies/hysteresis_realisations_sweep.hysteresis.md
      - studies/bifurcation_R80_branch.branch.md
      - studies/bifurcation_spheres.bifurcation.md
      - studies/bifurcation_refinement.bifurcation.md
      - studies/hexagons_sphere_sweep.hexagons.md
      - studies/hexagons_check_sweep.hexagons.md
      - studies/torus_regions_sweep.torus.md
      - studies/torus_regions_check_sweep.torus.md
      - studies/phase_diagram_sphere_sweep.phase.md
      - studies/phase_diagram_check_sweep.phase.md
      - studies/defects_compression_sweep.defects_compression.md
      - studies/defects_compression_small_sweep.defects_compression.md
      - studies/defects_compression_small_halfrate_sweep.defects_compression.md
      - studies/defects_compression_rate_scan.md
      - studies/defects_quench_sweep.defects_quench.md
      - studies/defects_quench_small_sweep.defects_quench.md
      - studies/ellipsoid_defects_sweep.ellipsoid.md
      - studies/ellipsoid_check_sweep.ellipsoid.md
  - API reference:
      - sandbox (top level): api/sandbox.md
      - sandbox.api: api/api.md
      - sandbox.config and sandbox.plan: api/config.md
      - sandbox.experiment: api/experiment.md
      - geometries: api/geometries.md
      - sandbox.models: api/models.md
      - sandbox.theory: api/theory.md
      - sandbox.solvers: api/solvers.md
      - sandbox.trackers: api/trackers.md
      - sandbox.analysis and sandbox.patterns: api/analysis.md
      - sandbox.plotting: api/plotting.md
      - sandbox.movie: api/movie.md
      - sandbox.export: api/export.md
      - sandbox.protocol: api/protocol.md
      - sandbox.sweep: api/sweep.md
      - sandbox.steady: api/steady.md
      - sandbox.studies: api/studies.md
