base: &b
  lr: 0.001
  steps: 5
mapping:
  <<: *b
  steps: 7
list:
  - 1
  - 2.5
