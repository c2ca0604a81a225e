format: jb-book
root: book/intro
parts:
  - caption: The paper, section by section
    numbered: true
    chapters:
      - file: notebooks/01_descriptor_model
      - file: notebooks/02_robust_lq_synthesis
      - file: notebooks/03_reference_model_and_P
      - file: notebooks/04_theorem2_vertex_stability
      - file: notebooks/05_friction_simulation
      - file: notebooks/06_parameter_sweeps
      - file: notebooks/07_plant_recovery
      - file: notebooks/08_gain_scheduling
      - file: notebooks/09_design_comparison
  - caption: Beyond the paper
    numbered: true
    chapters:
      - file: notebooks/10_two_mass_benchmark
  - caption: Reference
    chapters:
      - file: book/rerun
      - file: book/equations
      - file: book/errata
      - file: book/references
