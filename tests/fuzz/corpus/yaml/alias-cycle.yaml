a:: &x {es, e: *x, e: *x}
