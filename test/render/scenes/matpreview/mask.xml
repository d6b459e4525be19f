<!-- matpreview's preview object: a diffuse cut out by the leaf's opacity mask. -->
<bsdf type="mask">
    <texture type="bitmap" name="opacity">
        <string name="filename" value="../../common/textures/leaf_mask.png"/>
        <boolean name="raw" value="true"/>
    </texture>
    <bsdf type="twosided">
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.2, 0.6, 0.1"/>
        </bsdf>
    </bsdf>
</bsdf>
