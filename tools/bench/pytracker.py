"""A plain pure-Python ILC-MFAC tracker (SPEC section 1, both laws): the yardstick of make
bench's Python rows (what a user would write without navctl). It follows SPEC's order of
operations with the math module, so it also gives the C core's bits (tests/py checks that);
it has no input checks, no learned-state format and no actuator limit."""
import math

PI = 3.14159265358979323846


class PyTracker:
    def __init__(self, law="conventional", alpha=1.0, eta=1.0, rho=0.2, lambda_=1.0, mu=2.0,
                 beta=0.4, phi1=0.4, eps=0.01, K=500):
        self.exp = law == "exponential"
        self.alpha, self.eta, self.rho, self.lam, self.mu = alpha, eta, rho, lambda_, mu
        self.beta, self.phi1, self.eps, self.K = beta, phi1, eps, K
        self.n = 1
        self.uf_prev = [0.0] * (K + 2)
        self.e_prev = [0.0] * (K + 2)
        self._start()

    def _start(self):
        self.k = 1
        self.phi = self.phi1
        self.ub1 = self.ub2 = self.y1 = self.yd1 = 0.0
        self.uf = [0.0] * (self.K + 2)
        self.e = [0.0] * (self.K + 2)

    def step(self, y, yd_next):
        k = self.k
        du = self.ub1 - self.ub2
        if k == 1:
            phi = self.phi1
        else:
            self.e[k] = self.yd1 - y
            dy = y - self.y1
            if self.exp:
                de = self.mu + self.alpha * math.exp(-math.atan(PI * math.fabs(du)))
            else:
                de = self.mu + self.alpha * (du * du)
            phi = self.phi + ((self.eta * du) / de) * (dy - self.phi * du)
        reset = k >= 3 and (phi <= self.eps or math.fabs(du) <= self.eps)
        uf = self.uf_prev[k] + self.beta * self.e_prev[k + 1] if self.n > 1 else 0.0
        ub = 0.0
        if k > 1:
            if self.exp:
                dc = self.lam + self.alpha * math.exp(-math.atan(PI * math.fabs(phi)))
            else:
                dc = self.lam + self.alpha * (phi * phi)
            ub = self.ub1 + ((self.rho * phi) / dc) * (yd_next - y)
        if reset:
            phi = self.phi1
        u = uf + ub
        self.uf[k] = uf
        self.phi = phi
        self.ub2 = self.ub1
        self.ub1 = ub
        self.y1 = y
        self.yd1 = yd_next
        self.k = k + 1
        return u

    def end_iteration(self, y_last):
        self.e[self.K + 1] = self.yd1 - y_last
        self.uf_prev, self.e_prev = self.uf, self.e
        self.n += 1
        self._start()

    def metrics(self):
        s = 0.0
        mx = 0.0
        for k in range(2, self.K + 2):
            e = self.e_prev[k]
            s = s + e * e
            mx = max(mx, math.fabs(e))
        return s / self.K, mx
