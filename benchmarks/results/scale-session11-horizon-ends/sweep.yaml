name: horizon-ends
duration: 900.0
seeds:
  from: 1
  count: 3
scenarios:
- generate: warehouse
  robots: 64
  objects: 16
- generate: warehouse
  robots: 32
  objects: 8
