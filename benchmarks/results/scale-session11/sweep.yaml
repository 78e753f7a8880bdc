name: scale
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
- generate: warehouse
  robots: 16
  objects: 4
- generate: warehouse
  robots: 8
  objects: 2
- generate: warehouse
  robots: 4
  objects: 1
