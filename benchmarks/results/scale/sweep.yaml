name: scale
duration: 900.0
seeds:
  from: 1
  count: 1
scenarios:
- generate: warehouse
  robots: 512
  objects: 128
- generate: warehouse
  robots: 256
  objects: 64
- generate: warehouse
  robots: 128
  objects: 32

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
