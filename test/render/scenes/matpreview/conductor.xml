<!-- matpreview's preview object: smooth gold from the measured spectra (ior/Au.*.spd). -->
<bsdf type="conductor">
    <string name="material" value="Au"/>
</bsdf>
