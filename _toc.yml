format: jb-book
root: book/intro
parts:
  - caption: The paper, section by section
    chapters:
      - file: notebooks/01_descriptor_model
  - caption: Reference
    chapters:
      - file: book/errata
      - file: book/references
