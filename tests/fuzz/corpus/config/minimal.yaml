station: {id: F-1}
lanes:
  - lane: 1
    channels:
      - {name: a, stream: 1, index: 0, bar: 1, end: front}
      - {name: b, stream: 1, index: 1, bar: 1, end: rear}
      - {name: c, stream: 1, index: 2, bar: 2, end: front}
      - {name: d, stream: 1, index: 3, bar: 2, end: rear}
      - {name: e, stream: 1, index: 4, bar: 3, end: front}
      - {name: f, stream: 1, index: 5, bar: 3, end: rear}
classification:
  tls:
    rules: [{class: Pkw, axles: [2, 3], gvw_kn: [0, 40]}]
  tls5: {Pkw: Pkw-group, nk: nk}
limits: {gross_kn: {2: 176}}
sources: [{name: s, kind: tcp, address: localhost, port: 1}]
logging: {level: 7}
