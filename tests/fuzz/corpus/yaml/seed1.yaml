a: 1
b: [1, 2.5, x]
c: {d: &x yes, e: *x}
