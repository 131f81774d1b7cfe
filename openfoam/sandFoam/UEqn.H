// Volume-averaged momentum equation (docs/physics.md, the gas), per unit mixture
// volume, divided by rho_f:
//
//   ddt(alpha, U) + div(alphaPhi, U)
//     - laplacian(alpha nuEff, U) - div(alpha nuEff dev2(T(grad U)))
//     + Ksl U                                   (implicit, fvm::Sp)
//   = - alpha grad p + Sdrag                    (explicit source)
//
// The viscous terms are those of the stock linear-viscous stress with the
// phase fraction alpha inside the divergence (alpha nuEff (grad U + grad U^T),
// deviatoric). With alpha = 1, Ksl = 0, Sdrag = 0 this is exactly the
// momentum equation of pimpleFoam.

volScalarField alphaNuEff("alphaNuEff", alpha*turbulence->nuEff());

tmp<fvVectorMatrix> tUEqn
(
    fvm::ddt(alpha, U)
  + fvm::div(alphaPhi, U)
  - fvm::laplacian(alphaNuEff, U)
  - fvc::div(alphaNuEff*dev2(T(fvc::grad(U))))
  + fvm::Sp(Ksl, U)
 ==
    Sdrag
);
fvVectorMatrix& UEqn = tUEqn.ref();

UEqn.relax();

if (pimple.momentumPredictor())
{
    solve(UEqn == -alpha*fvc::grad(p));
}
